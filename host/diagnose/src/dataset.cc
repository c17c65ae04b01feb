#include "clothmpc/diagnose/dataset.h"

#include <algorithm>
#include <cmath>
#include <utility>
#include <cstdio>
#include <limits>

#include "clothmpc/common/error.h"

namespace clothmpc::diagnose {

namespace {

std::string Seconds(double t) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.6g s", t);
  return buf;
}

// The track that drives the model must cover the frames: a command that starts after the
// first frame or ends before the last would be held constant there, and the model would be
// scored on a motion nobody commanded.
void CheckTrackCovers(const std::string& name, const recording::Recording& r, runner::Drive drive) {
  const recording::Track* track = drive == runner::Drive::kCommand ? &*r.grasp
                                  : drive == runner::Drive::kTcp   ? &*r.tcp
                                                                   : nullptr;
  if (track == nullptr) return;
  const char* file = drive == runner::Drive::kCommand ? "grasp.csv" : "tcp.csv";
  // One sample step of slack at either end: a 100 Hz command around 10 Hz frames.
  const double slack = track->t_s.size() > 1 ? (track->t_s.back() - track->t_s.front()) / static_cast<double>(track->t_s.size() - 1) : 0.0;
  if (track->t_s.front() > r.t_s.front() + slack + 1e-9 || track->t_s.back() < r.t_s.back() - slack - 1e-9) {
    throw InputError(name + "/" + file + ": covers " + Seconds(track->t_s.front()) + " to " + Seconds(track->t_s.back()) +
                     ", the frames " + Seconds(r.t_s.front()) + " to " + Seconds(r.t_s.back()) +
                     "; expected a track that covers every frame (trim the recording with clothmpc import --trim-s)");
  }
}

}  // namespace

bool Dataset::driven_by_tcp() const {
  return !drives.empty() && std::all_of(drives.begin(), drives.end(), [](runner::Drive d) { return d == runner::Drive::kTcp; });
}

int Dataset::num_heldout_blocks() const {
  int n = 0;
  for (const Block& b : blocks) n += b.heldout ? 1 : 0;
  return n;
}

double NoiseSigma(const Eigen::MatrixXd& p) {
  const Eigen::Index T = p.cols();
  if (T < 5) return 0;
  double sum = 0;
  long count = 0;
  for (Eigen::Index t = 2; t + 2 < T; ++t) {
    const Eigen::VectorXd d4 = p.col(t - 2) - 4 * p.col(t - 1) + 6 * p.col(t) - 4 * p.col(t + 1) + p.col(t + 2);
    sum += d4.squaredNorm();
    count += d4.size();
  }
  return count > 0 ? std::sqrt(sum / static_cast<double>(count) / 70.0) : 0.0;
}

double NoiseSigmaAt(const Eigen::MatrixXd& p, const std::vector<double>& t_s) {
  const Eigen::Index T = p.cols();
  if (T < 5) return 0;
  double sum = 0, weight = 0;
  for (Eigen::Index t = 2; t + 2 < T; ++t) {
    double w[5];
    for (int i = 0; i < 5; ++i) {
      double prod = 1;
      for (int j = 0; j < 5; ++j) {
        if (j != i) prod *= t_s[static_cast<size_t>(t - 2 + i)] - t_s[static_cast<size_t>(t - 2 + j)];
      }
      w[i] = 1.0 / prod;
    }
    // Scaled so that a uniform step gives the (1, -4, 6, -4, 1) stencil: the weights are then
    // of order 1 whatever the frame rate (no overflow of h^-4), and the ratio is unchanged.
    const double h = (t_s[static_cast<size_t>(t + 2)] - t_s[static_cast<size_t>(t - 2)]) / 4;
    const double scale = 24 * h * h * h * h;
    Eigen::VectorXd d = Eigen::VectorXd::Zero(p.rows());
    double w2 = 0;
    for (int i = 0; i < 5; ++i) {
      d += (w[i] * scale) * p.col(t - 2 + i);
      w2 += (w[i] * scale) * (w[i] * scale);
    }
    sum += d.squaredNorm();
    weight += w2 * static_cast<double>(d.size());
  }
  return weight > 0 ? std::sqrt(sum / weight) : 0.0;
}

namespace {

// --align-command: the mean offset of both corners at frame 0 (mesh upper corners - the
// driving path: the command, or the corners of the measured TCP), added to every sample of that
// path (a TCP's position; both corners move with it).
Eigen::Vector3d AlignCommand(recording::Recording& r, runner::Drive drive, const AlignOptions& options) {
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  if (options.align_command_offset && (drive == runner::Drive::kCommand || drive == runner::Drive::kTcp)) {
    const Eigen::MatrixXd u = runner::DrivingCorners(r, drive, options.tcp_offset_m);
    const Eigen::MatrixXd m = runner::DrivingCorners(r, runner::Drive::kMesh);
    offset = 0.5 * ((m.col(0).head<3>() - u.col(0).head<3>()) + (m.col(0).tail<3>() - u.col(0).tail<3>()));
    if (drive == runner::Drive::kCommand) {
      for (Eigen::Index k = 0; k < r.grasp->values.rows(); ++k) {
        r.grasp->values.row(k).head<3>() += offset.transpose();
        r.grasp->values.row(k).tail<3>() += offset.transpose();
      }
    } else {
      for (Eigen::Index k = 0; k < r.tcp->values.rows(); ++k) r.tcp->values.row(k).head<3>() += offset.transpose();
    }
  }
  return offset;
}

// The fitting and held-out blocks of recording i, appended to d.blocks.
void CutBlocks(Dataset& d, const recording::Recording& r, int i, const AlignOptions& options) {
  const int T = r.num_frames();
  const double ts_s = d.ts_s;
  // Blocks of block_s from frame 1 (frame 0 is the replay's start, error 0 by construction).
  // On uniform frames a block is a whole number of steps; otherwise the blocks are cut by
  // time, from frame 1's time.
  const int per = std::max(2, static_cast<int>(std::lround(options.block_s / ts_s)));
  const double span = d.uniform_frames ? per * ts_s : options.block_s;
  const double t1 = r.t_s[1];
  int k = 0;
  for (int first = 1; first < T; ++k) {
    int last = first;
    if (d.uniform_frames) {
      last = std::min(T, first + per);
    } else {
      const double end = t1 + (k + 1) * span;
      while (last < T && r.t_s[static_cast<size_t>(last)] < end - 1e-9) ++last;
      if (last == first) {  // a gap longer than a block: the empty block is skipped
        continue;
      }
    }
    Block b;
    b.recording = static_cast<int>(i);
    b.first = first;
    b.last = last;
    first = last;
    const bool short_tail = d.uniform_frames
                                ? b.last - b.first < per / 2
                                : b.last == T && r.t_s[static_cast<size_t>(T - 1)] - r.t_s[static_cast<size_t>(b.first)] < span / 2;
    if (short_tail && !d.blocks.empty() && d.blocks.back().recording == b.recording) {
      d.blocks.back().last = b.last;  // a short tail joins the block before it
      continue;
    }
    b.heldout = options.holdout == Holdout::kWindows ? (k % 2 == 1) : (i % 2 == 1);
    d.blocks.push_back(b);
  }
}

// The white vision noise of one recording.
double RecordingNoise(const Dataset& d, const recording::Recording& r, runner::Drive drive, const AlignOptions& options) {
  // Uniform frames: 4th differences of the whole mesh (they cancel the motion up to cubic at
  // the model's step). Camera frames (about 10 Hz, irregular): over five frames (0.4 s) the
  // cloth's swing is not cubic and leaks into the estimate, so the grasped corners are used
  // with the commanded (or measured) path taken out, which leaves the noise.
  double s = 0;
  if (d.uniform_frames) {
    s = NoiseSigma(r.positions);
  } else if (drive == runner::Drive::kMesh) {
    s = NoiseSigmaAt(r.positions, r.t_s);
  } else {
    const Eigen::MatrixXd relative = runner::DrivingCorners(r, runner::Drive::kMesh) - runner::DrivingCorners(r, drive, options.tcp_offset_m);
    s = NoiseSigmaAt(relative, r.t_s);
  }
  return s;
}

}  // namespace

Dataset Align(const std::vector<std::string>& names, const std::vector<recording::Recording>& recordings,
              const mesh::Grid& grid, double ts_s, const AlignOptions& options) {
  Dataset d;
  d.grid = grid;
  d.ts_s = ts_s;
  d.names = names;
  d.tcp_offset_m = options.tcp_offset_m;
  d.start = options.start;
  d.all_have_tcp = !recordings.empty();
  d.all_have_grasp = !recordings.empty();
  if (!(options.block_s >= 2 * ts_s)) {
    throw InputError("--block-s " + std::to_string(options.block_s) + ": expected at least two steps (" +
                     std::to_string(2 * ts_s) + " s)");
  }
  if (options.holdout == Holdout::kRecordings && recordings.size() < 2) {
    throw InputError("--holdout recordings needs at least two recordings (one to fit, one to hold out); got " +
                     std::to_string(recordings.size()));
  }
  double noise2 = 0;
  long noise_n = 0;
  std::vector<double> intervals;
  for (size_t i = 0; i < recordings.size(); ++i) {
    const recording::Recording& in = recordings[i];
    d.uniform_frames = d.uniform_frames && runner::StepsPerFrame(in, ts_s);
    for (int t = 1; t < in.num_frames(); ++t) intervals.push_back(in.t_s[static_cast<size_t>(t)] - in.t_s[static_cast<size_t>(t - 1)]);
  }
  if (!intervals.empty()) {
    std::nth_element(intervals.begin(), intervals.begin() + static_cast<long>(intervals.size() / 2), intervals.end());
    d.feature_step_s = intervals[intervals.size() / 2];
  }
  if (d.uniform_frames) d.feature_step_s = ts_s;
  for (size_t i = 0; i < recordings.size(); ++i) {
    const recording::Recording& in = recordings[i];
    recording::Recording r = recording::ToGrid(in, grid);
    runner::Drive drive;
    try {
      drive = runner::ResolveDrive(r, options.drive);
    } catch (const InputError& e) {
      throw InputError(names[i] + ": ", e);
    }
    const Eigen::Vector3d offset = AlignCommand(r, drive, options);
    d.all_have_tcp = d.all_have_tcp && r.tcp.has_value();
    d.all_have_grasp = d.all_have_grasp && r.grasp.has_value();
    const int T = r.num_frames();
    if (T < 3) throw InputError(names[i] + ": " + std::to_string(T) + " frames; expected at least 3");
    CheckTrackCovers(names[i], r, drive);
    CutBlocks(d, r, static_cast<int>(i), options);
    const double s = RecordingNoise(d, r, drive, options);
    noise2 += s * s * static_cast<double>(T);
    noise_n += T;
    d.recordings.push_back(std::move(r));
    d.drives.push_back(drive);
    d.command_offset_m.push_back(offset);
  }
  d.noise_sigma_m = noise_n > 0 ? std::sqrt(noise2 / static_cast<double>(noise_n)) : 0.0;
  if (options.noise_sigma_m > 0) {
    d.noise_sigma_m = options.noise_sigma_m;
    d.noise_given = true;
  }
  int fit = 0;
  for (const Block& b : d.blocks) fit += b.heldout ? 0 : 1;
  if (d.num_heldout_blocks() == 0 || fit == 0) {
    throw InputError("the recordings give " + std::to_string(fit) + " fitting and " +
                     std::to_string(d.num_heldout_blocks()) + " held-out blocks of " + std::to_string(options.block_s) +
                     " s; expected at least one of each (longer recordings or a smaller --block-s)");
  }
  return d;
}

std::vector<runner::ReplayResult> ReplayAll(loader::ModelComponent& model, const Dataset& data) {
  std::vector<runner::ReplayResult> out;
  runner::ReplayOptions o;
  o.tcp_offset_m = data.tcp_offset_m;
  o.start = data.start;
  for (size_t i = 0; i < data.recordings.size(); ++i) {
    o.drive = data.drives[i];
    out.push_back(runner::Replay(model, data.recordings[i], o));
  }
  return out;
}

Eigen::VectorXd MeshSquaredError(const runner::ReplayResult& r) {
  const int n = r.grid.num_nodes();
  const Eigen::MatrixXd e = r.model - r.real;
  Eigen::VectorXd out(e.cols());
  for (Eigen::Index t = 0; t < e.cols(); ++t) out[t] = e.col(t).squaredNorm() / n;
  return out;
}

namespace {

// Per frame, the mean over the two lower corners of |model - real|² (3D).
Eigen::VectorXd LowerCornerSquaredError(const Eigen::MatrixXd& model, const Eigen::MatrixXd& real, const mesh::Grid& grid) {
  const int n = grid.num_nodes();
  Eigen::VectorXd out(real.cols());
  for (Eigen::Index t = 0; t < real.cols(); ++t) {
    double s = 0;
    for (int k : {grid.lower_left(), grid.lower_right()}) {
      for (int a = 0; a < 3; ++a) s += (model(a * n + k, t) - real(a * n + k, t)) * (model(a * n + k, t) - real(a * n + k, t));
    }
    out[t] = s / 2;
  }
  return out;
}

}  // namespace

Eigen::VectorXd CornerSquaredError(const runner::ReplayResult& r) { return LowerCornerSquaredError(r.model, r.real, r.grid); }

Eigen::VectorXd RigidCornerSquaredError(const runner::ReplayResult& r) {
  return LowerCornerSquaredError(runner::RigidBaseline(r.real, r.input, r.grid), r.real, r.grid);
}

Scores Score(const Dataset& data, const std::vector<runner::ReplayResult>& replays) {
  Scores s;
  const size_t R = replays.size();
  std::vector<Eigen::VectorXd> mesh(R), corner(R), rigid(R);
  for (size_t i = 0; i < R; ++i) {
    mesh[i] = MeshSquaredError(replays[i]);
    corner[i] = CornerSquaredError(replays[i]);
    rigid[i] = RigidCornerSquaredError(replays[i]);
  }
  std::vector<double> h_sum(R, 0), hc_sum(R, 0), hr_sum(R, 0);
  std::vector<long> h_n(R, 0);
  double fit_sum = 0, ho_sum = 0, hoc_sum = 0, hor_sum = 0;
  long fit_n = 0, ho_n = 0;
  for (const Block& b : data.blocks) {
    const size_t i = static_cast<size_t>(b.recording);
    const double m = mesh[i].segment(b.first, b.last - b.first).sum();
    const double c = corner[i].segment(b.first, b.last - b.first).sum();
    const double rc = rigid[i].segment(b.first, b.last - b.first).sum();
    const long n = b.last - b.first;
    s.block_mse.push_back(m / static_cast<double>(n));
    if (b.heldout) {
      ho_sum += m, hoc_sum += c, hor_sum += rc, ho_n += n;
      h_sum[i] += m, hc_sum[i] += c, hr_sum[i] += rc, h_n[i] += n;
    } else {
      fit_sum += m, fit_n += n;
    }
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  s.fit_mse = fit_n ? fit_sum / static_cast<double>(fit_n) : nan;
  s.heldout_mse = ho_n ? ho_sum / static_cast<double>(ho_n) : nan;
  s.heldout_corner_mse = ho_n ? hoc_sum / static_cast<double>(ho_n) : nan;
  s.heldout_rigid_corner_mse = ho_n ? hor_sum / static_cast<double>(ho_n) : nan;
  for (size_t i = 0; i < R; ++i) {
    s.heldout_rmse_m.push_back(h_n[i] ? std::sqrt(h_sum[i] / static_cast<double>(h_n[i])) : nan);
    s.heldout_corner_rmse_m.push_back(h_n[i] ? std::sqrt(hc_sum[i] / static_cast<double>(h_n[i])) : nan);
    s.heldout_rigid_corner_rmse_m.push_back(h_n[i] ? std::sqrt(hr_sum[i] / static_cast<double>(h_n[i])) : nan);
  }
  s.finite = std::isfinite(s.fit_mse) && std::isfinite(s.heldout_mse);
  return s;
}

}  // namespace clothmpc::diagnose
