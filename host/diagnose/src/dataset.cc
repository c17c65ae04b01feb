#include "clothmpc/diagnose/dataset.h"

#include <cmath>
#include <limits>

#include "clothmpc/common/error.h"

namespace clothmpc::diagnose {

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

Dataset Align(const std::vector<std::string>& names, const std::vector<recording::Recording>& recordings,
              const mesh::Grid& grid, double ts_s, const AlignOptions& options) {
  Dataset d;
  d.grid = grid;
  d.ts_s = ts_s;
  d.names = names;
  d.tcp_offset_m = options.tcp_offset_m;
  d.start = options.start;
  d.all_have_tcp = !recordings.empty();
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
  for (size_t i = 0; i < recordings.size(); ++i) {
    const recording::Recording& in = recordings[i];
    const double step = in.UniformStep();
    if (std::abs(step - ts_s) > 1e-9) {
      throw InputError(names[i] + ": its step is " + std::to_string(step) + " s, expected " + std::to_string(ts_s) +
                       " s (all recordings at one uniform step; import with --ts)");
    }
    recording::Recording r = recording::ToGrid(in, grid);
    runner::Drive drive;
    try {
      drive = runner::ResolveDrive(r, options.drive);
    } catch (const InputError& e) {
      throw InputError(names[i] + ": ", e);
    }
    Eigen::Vector3d offset = Eigen::Vector3d::Zero();
    if (options.align_command_offset && drive == runner::Drive::kCommand) {
      // The mean offset of both corners at frame 0: mesh upper corners - command.
      const Eigen::MatrixXd u = runner::DrivingCorners(r, drive, options.tcp_offset_m);
      const Eigen::MatrixXd m = runner::DrivingCorners(r, runner::Drive::kMesh);
      offset = 0.5 * ((m.col(0).head<3>() - u.col(0).head<3>()) + (m.col(0).tail<3>() - u.col(0).tail<3>()));
      for (Eigen::Index k = 0; k < r.grasp->values.rows(); ++k) {
        r.grasp->values.row(k).head<3>() += offset.transpose();
        r.grasp->values.row(k).tail<3>() += offset.transpose();
      }
    }
    d.all_have_tcp = d.all_have_tcp && r.tcp.has_value();
    const int T = r.num_frames();
    if (T < 3) throw InputError(names[i] + ": " + std::to_string(T) + " frames; expected at least 3");
    // Blocks of block_s from frame 1 (frame 0 is the replay's start, error 0 by construction).
    const int per = std::max(2, static_cast<int>(std::lround(options.block_s / ts_s)));
    int k = 0;
    for (int first = 1; first < T; first += per, ++k) {
      Block b;
      b.recording = static_cast<int>(i);
      b.first = first;
      b.last = std::min(T, first + per);
      if (b.last - b.first < per / 2 && !d.blocks.empty() && d.blocks.back().recording == b.recording) {
        d.blocks.back().last = b.last;  // a short tail joins the block before it
        continue;
      }
      b.heldout = options.holdout == Holdout::kWindows ? (k % 2 == 1) : (i % 2 == 1);
      d.blocks.push_back(b);
    }
    const double s = NoiseSigma(r.positions);
    noise2 += s * s * static_cast<double>(T);
    noise_n += T;
    d.recordings.push_back(std::move(r));
    d.drives.push_back(drive);
    d.command_offset_m.push_back(offset);
  }
  d.noise_sigma_m = noise_n > 0 ? std::sqrt(noise2 / static_cast<double>(noise_n)) : 0.0;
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

Eigen::VectorXd CornerSquaredError(const runner::ReplayResult& r) {
  const int n = r.grid.num_nodes();
  const Eigen::MatrixXd e = r.model - r.real;
  Eigen::VectorXd out(e.cols());
  for (Eigen::Index t = 0; t < e.cols(); ++t) {
    double s = 0;
    for (int k : {r.grid.lower_left(), r.grid.lower_right()}) {
      for (int a = 0; a < 3; ++a) s += e(a * n + k, t) * e(a * n + k, t);
    }
    out[t] = s / 2;
  }
  return out;
}

Scores Score(const Dataset& data, const std::vector<runner::ReplayResult>& replays) {
  Scores s;
  const size_t R = replays.size();
  std::vector<Eigen::VectorXd> mesh(R), corner(R);
  for (size_t i = 0; i < R; ++i) {
    mesh[i] = MeshSquaredError(replays[i]);
    corner[i] = CornerSquaredError(replays[i]);
  }
  std::vector<double> h_sum(R, 0), hc_sum(R, 0);
  std::vector<long> h_n(R, 0);
  double fit_sum = 0, ho_sum = 0, hoc_sum = 0;
  long fit_n = 0, ho_n = 0;
  for (const Block& b : data.blocks) {
    const size_t i = static_cast<size_t>(b.recording);
    const double m = mesh[i].segment(b.first, b.last - b.first).sum();
    const double c = corner[i].segment(b.first, b.last - b.first).sum();
    const long n = b.last - b.first;
    s.block_mse.push_back(m / static_cast<double>(n));
    if (b.heldout) {
      ho_sum += m, hoc_sum += c, ho_n += n;
      h_sum[i] += m, hc_sum[i] += c, h_n[i] += n;
    } else {
      fit_sum += m, fit_n += n;
    }
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  s.fit_mse = fit_n ? fit_sum / static_cast<double>(fit_n) : nan;
  s.heldout_mse = ho_n ? ho_sum / static_cast<double>(ho_n) : nan;
  s.heldout_corner_mse = ho_n ? hoc_sum / static_cast<double>(ho_n) : nan;
  for (size_t i = 0; i < R; ++i) {
    s.heldout_rmse_m.push_back(h_n[i] ? std::sqrt(h_sum[i] / static_cast<double>(h_n[i])) : nan);
    s.heldout_corner_rmse_m.push_back(h_n[i] ? std::sqrt(hc_sum[i] / static_cast<double>(h_n[i])) : nan);
  }
  s.finite = std::isfinite(s.fit_mse) && std::isfinite(s.heldout_mse);
  return s;
}

}  // namespace clothmpc::diagnose
