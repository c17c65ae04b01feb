#include "clothmpc/runner/replay.h"

#include <algorithm>
#include <utility>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "clothmpc/common/atomic_file.h"
#include "clothmpc/common/error.h"
#include "clothmpc/mesh/frames.h"
#include "clothmpc/recording/metrics.h"

namespace clothmpc::runner {

Drive ParseDrive(const std::string& name) {
  if (name == "auto") return Drive::kAuto;
  if (name == "mesh") return Drive::kMesh;
  if (name == "command") return Drive::kCommand;
  if (name == "tcp") return Drive::kTcp;
  throw InputError("--drive " + name + ": expected auto, mesh, command or tcp");
}

const char* DriveName(Drive drive) {
  switch (drive) {
    case Drive::kAuto: return "auto";
    case Drive::kMesh: return "mesh";
    case Drive::kCommand: return "command";
    case Drive::kTcp: return "tcp";
  }
  return "?";
}

Drive ResolveDrive(const recording::Recording& rec, Drive drive) {
  if (drive == Drive::kAuto) return rec.grasp ? Drive::kCommand : Drive::kMesh;
  if (drive == Drive::kCommand && !rec.grasp) {
    throw InputError("the recording has no grasp.csv; --drive command needs the commanded upper-corner path");
  }
  if (drive == Drive::kTcp && !rec.tcp) throw InputError("the recording has no tcp.csv; --drive tcp needs the measured TCP");
  return drive;
}

Eigen::MatrixXd SampleTrack(const recording::Track& track, const std::vector<double>& t_s) {
  const int rows = static_cast<int>(track.t_s.size()), cols = static_cast<int>(track.values.cols());
  Eigen::MatrixXd out(cols, static_cast<Eigen::Index>(t_s.size()));
  int j = 0;
  for (size_t i = 0; i < t_s.size(); ++i) {
    const double t = t_s[i];
    const Eigen::Index c = static_cast<Eigen::Index>(i);
    if (rows == 1 || t <= track.t_s.front()) {
      out.col(c) = track.values.row(0).transpose();
      continue;
    }
    if (t >= track.t_s.back()) {
      out.col(c) = track.values.row(rows - 1).transpose();
      continue;
    }
    while (j + 1 < rows && track.t_s[static_cast<size_t>(j + 1)] < t) ++j;
    while (j > 0 && track.t_s[static_cast<size_t>(j)] > t) --j;
    const double t0 = track.t_s[static_cast<size_t>(j)], t1 = track.t_s[static_cast<size_t>(j + 1)];
    const double w = t1 > t0 ? (t - t0) / (t1 - t0) : 0.0;
    out.col(c) = ((1 - w) * track.values.row(j) + w * track.values.row(j + 1)).transpose();
  }
  return out;
}

namespace {

// The rigid piece's width: the cloth's at frame 0 (the bar holds it).
double BarWidth(const recording::Recording& rec) {
  const int n = rec.grid.num_nodes(), ul = rec.grid.upper_left(), ur = rec.grid.upper_right();
  const Eigen::Vector3d l0(rec.positions(ul, 0), rec.positions(n + ul, 0), rec.positions(2 * n + ul, 0));
  const Eigen::Vector3d r0(rec.positions(ur, 0), rec.positions(n + ur, 0), rec.positions(2 * n + ur, 0));
  return (r0 - l0).norm();
}

// TCP poses (7 x T: x, y, z, qx, qy, qz, qw) to the upper corners through the rigid bar.
Eigen::MatrixXd CornersOfPoses(const Eigen::MatrixXd& pose, double width, double tcp_offset_m) {
  Eigen::MatrixXd u(6, pose.cols());
  for (Eigen::Index t = 0; t < pose.cols(); ++t) {
    Eigen::Quaterniond q(pose(6, t), pose(3, t), pose(4, t), pose(5, t));  // linear in q, renormalised
    q.normalize();
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = q.toRotationMatrix();
    X.translation() = pose.col(t).head<3>();
    const mesh::CornerPair c = mesh::CornersFromTcp(X, width, tcp_offset_m);
    u.col(t) << c.left_W, c.right_W;
  }
  return u;
}

// The mesh's own upper corners as a track (rows = frames), for interpolation between frames.
recording::Track UpperCornerTrack(const recording::Recording& rec) {
  const int n = rec.grid.num_nodes(), ul = rec.grid.upper_left(), ur = rec.grid.upper_right();
  recording::Track track;
  track.t_s = rec.t_s;
  track.values.resize(rec.num_frames(), 6);
  for (int a = 0; a < 3; ++a) {
    track.values.col(a) = rec.positions.row(a * n + ul).transpose();
    track.values.col(3 + a) = rec.positions.row(a * n + ur).transpose();
  }
  return track;
}

}  // namespace

Eigen::MatrixXd DrivingCorners(const recording::Recording& rec, Drive drive, double tcp_offset_m) {
  drive = ResolveDrive(rec, drive);
  const int n = rec.grid.num_nodes(), T = rec.num_frames();
  const int ul = rec.grid.upper_left(), ur = rec.grid.upper_right();
  Eigen::MatrixXd u(6, T);
  if (drive == Drive::kMesh) {
    for (int a = 0; a < 3; ++a) {
      u.row(a) = rec.positions.row(a * n + ul);
      u.row(3 + a) = rec.positions.row(a * n + ur);
    }
    return u;
  }
  return DrivingCornersAt(rec, drive, rec.t_s, tcp_offset_m);  // the tracks at the frame times
}

Eigen::MatrixXd DrivingCornersAt(const recording::Recording& rec, Drive drive, const std::vector<double>& t_s,
                                 double tcp_offset_m) {
  drive = ResolveDrive(rec, drive);
  if (drive == Drive::kMesh) return SampleTrack(UpperCornerTrack(rec), t_s);
  if (drive == Drive::kCommand) return SampleTrack(*rec.grasp, t_s);
  return CornersOfPoses(SampleTrack(*rec.tcp, t_s), BarWidth(rec), tcp_offset_m);
}

bool StepsPerFrame(const recording::Recording& rec, double ts_s) {
  const double step = rec.UniformStep();
  if (!(ts_s > 0)) return true;  // a model without a step of its own takes the frames' (legacy plug-ins)
  return step > 0 && std::abs(step - ts_s) <= 1e-9;
}

namespace {

// One coordinate of a lower corner under the rigid baseline: the driving corner's coordinate
// `input_row` plus the frame-0 offset between the two, over every frame (the one place of the
// baseline's formula).
Eigen::RowVectorXd RigidRow(const Eigen::MatrixXd& real, const Eigen::MatrixXd& input, Eigen::Index row,
                            Eigen::Index input_row) {
  const double offset = real(row, 0) - input(input_row, 0);
  return input.row(input_row).array() + offset;
}

}  // namespace

Eigen::MatrixXd RigidBaseline(const Eigen::MatrixXd& real, const Eigen::MatrixXd& input, const mesh::Grid& grid) {
  const int n = grid.num_nodes();
  Eigen::MatrixXd rigid = real;
  for (const auto& [lower, side] : {std::pair<int, int>{grid.lower_left(), 0}, {grid.lower_right(), 3}}) {
    for (int a = 0; a < 3; ++a) rigid.row(a * n + lower) = RigidRow(real, input, a * n + lower, side + a);
  }
  return rigid;
}

namespace {

// R_WL of driving corners (xL, yL, zL, xR, yR, zR), or false where the grasp has no line (the
// corners together, or one above the other).
bool GraspFrame(const Eigen::VectorXd& corners, Eigen::Matrix3d* R) {
  try {
    *R = mesh::LocalFrame({corners.head<3>(), corners.segment<3>(3)});
    return true;
  } catch (const RuntimeError&) {
    return false;
  }
}

// The turn R_to R_fromᵀ between two grasp frames; the identity where either is undefined.
Eigen::Matrix3d Turn(bool from_ok, const Eigen::Matrix3d& R_from, const Eigen::VectorXd& corners_to) {
  Eigen::Matrix3d R_to;
  if (!from_ok || !GraspFrame(corners_to, &R_to)) return Eigen::Matrix3d::Identity();
  return R_to * R_from.transpose();
}

}  // namespace

Eigen::Matrix3d GraspTurn(const Eigen::VectorXd& corners_from, const Eigen::VectorXd& corners_to) {
  Eigen::Matrix3d R_from;
  const bool from_ok = GraspFrame(corners_from, &R_from);
  return Turn(from_ok, R_from, corners_to);
}

Eigen::Vector3d TurningRigidAt(const Eigen::VectorXd& corners_from, const Eigen::VectorXd& corners_to,
                               const Eigen::Vector3d& lower_from, int side) {
  return corners_to.segment<3>(side) + GraspTurn(corners_from, corners_to) * (lower_from - corners_from.segment<3>(side));
}

namespace {

// The turning rigid baseline's lower-corner RMSE over the frames, from frame 0, pooled as
// recording::LowerCornerRmse pools the model's (each corner's RMS 3D error, then their RMS); the
// grasp's frame computed once per frame for both corners (TurningRigidAt's formula).
double TurningLowerCornerRmse(const Eigen::MatrixXd& real, const Eigen::MatrixXd& input, const mesh::Grid& grid) {
  const int n = grid.num_nodes();
  const int lower[2] = {grid.lower_left(), grid.lower_right()};
  auto node = [&](int k, Eigen::Index t) { return Eigen::Vector3d(real(k, t), real(n + k, t), real(2 * n + k, t)); };
  const Eigen::Vector3d offset0[2] = {node(lower[0], 0) - input.col(0).head<3>(), node(lower[1], 0) - input.col(0).segment<3>(3)};
  Eigen::Matrix3d R0;
  const bool frame0 = GraspFrame(input.col(0), &R0);
  double sum[2] = {0, 0};
  for (Eigen::Index t = 0; t < real.cols(); ++t) {
    const Eigen::Matrix3d turn = Turn(frame0, R0, input.col(t));
    for (int s = 0; s < 2; ++s) {
      sum[s] += (node(lower[s], t) - input.col(t).segment<3>(3 * s) - turn * offset0[s]).squaredNorm();
    }
  }
  return std::sqrt(0.5 * (sum[0] + sum[1]) / static_cast<double>(real.cols()));
}

// The rigid baseline's lower-corner RMSE without forming its 3N x T matrix: the same figure
// as recording::LowerCornerRmse(real, RigidBaseline(real, input, grid), grid), term by term.
double RigidLowerCornerRmse(const Eigen::MatrixXd& real, const Eigen::MatrixXd& input, const mesh::Grid& grid) {
  const int n = grid.num_nodes();
  const double frames = static_cast<double>(real.cols());
  double rmse[2];
  int side = 0;
  for (int lower : {grid.lower_left(), grid.lower_right()}) {
    double axis[3] = {0, 0, 0};
    for (int a = 0; a < 3; ++a) {
      const Eigen::Index row = a * n + lower;
      const Eigen::RowVectorXd rigid = RigidRow(real, input, row, 3 * side + a);
      for (Eigen::Index t = 0; t < real.cols(); ++t) {
        const double d = real(row, t) - rigid[t];
        axis[a] += d * d;
      }
    }
    rmse[side++] = std::sqrt((axis[0] + axis[1] + axis[2]) / frames);
  }
  return std::sqrt(0.5 * (rmse[0] * rmse[0] + rmse[1] * rmse[1]));
}

}  // namespace

ReplayResult Replay(loader::ModelComponent& model, const recording::Recording& rec_in, const ReplayOptions& options) {
  ReplayResult out;
  out.grid = {model.n_rows(), model.n_cols()};
  // A recording on the model's grid is read in place (a learning run replays it thousands of
  // times); another grid is brought to the model's once per replay.
  recording::Recording converted;
  if (!(rec_in.grid == out.grid)) converted = recording::ToGrid(rec_in, out.grid);
  const recording::Recording& rec = rec_in.grid == out.grid ? rec_in : converted;
  const int n = out.grid.num_nodes(), T = rec.num_frames();
  out.drive = ResolveDrive(rec, options.drive);
  out.input = DrivingCorners(rec, out.drive, options.tcp_offset_m);
  out.model_ts_s = model.info().ts_s;
  out.per_frame = StepsPerFrame(rec, out.model_ts_s);
  // Frame 0 with zero velocity (the authors' start); the rest shape of a linear model is frame 0.
  Eigen::VectorXd x0 = Eigen::VectorXd::Zero(6 * n);
  x0.head(3 * n) = rec.positions.col(0);
  if (options.start == Start::kFlat) {
    const Eigen::Vector3d ul = out.input.col(0).head<3>(), ur = out.input.col(0).tail<3>(), d = ur - ul;
    const double w = d.norm();
    x0 = mesh::FlatMesh(out.grid, w, w, 0.5 * (ul + ur) - Eigen::Vector3d(0, 0, w / 2), std::atan2(d.y(), d.x()));
  }
  model.Reset(x0);
  out.real = rec.positions;
  out.model.resize(3 * n, T);
  out.model.col(0) = x0.head(3 * n);
  out.t_s = rec.t_s;
  auto step_to = [&](const Eigen::VectorXd& corners, double dt) {
    clothmpc_grasp g{};
    g.struct_size = sizeof(g);
    for (int a = 0; a < 3; ++a) {
      g.left_W[a] = corners[a];
      g.right_W[a] = corners[3 + a];
    }
    model.Step(g, dt);
    ++out.model_steps;
  };
  // Frames replayed: all, unless the model's acceleration at frame t - 1 (from frames t - 2,
  // t - 1, t) crosses options.stop_above_acceleration_m_per_s2.
  int replayed = T;
  auto stop_at = [&](int t) {
    if (options.stop_above_acceleration_m_per_s2 <= 0 || t < 2) return false;
    const double h1 = rec.t_s[t - 1] - rec.t_s[t - 2], h2 = rec.t_s[t] - rec.t_s[t - 1];
    const Eigen::VectorXd a = 2 / (h1 + h2) * ((out.model.col(t) - out.model.col(t - 1)) / h2 - (out.model.col(t - 1) - out.model.col(t - 2)) / h1);
    if (!(a.squaredNorm() / n > options.stop_above_acceleration_m_per_s2 * options.stop_above_acceleration_m_per_s2)) return false;
    replayed = t + 1;
    out.stopped = true;
    return true;
  };
  if (out.per_frame) {
    // Uniform samples: every step is the recording's step exactly (differences of the rounded
    // times would differ from it in the last bits, and a stiff model amplifies that).
    const double uniform = rec.UniformStep();
    for (int t = 1; t < T; ++t) {
      step_to(out.input.col(t), uniform > 0 ? uniform : rec.t_s[t] - rec.t_s[t - 1]);
      out.model.col(t) = model.State().head(3 * n);
      if (stop_at(t)) break;
    }
  } else {
    // The model's own grid t_0 + k Ts up to the last frame; each frame between two steps gets
    // the linear interpolation of the two states (the data are never interpolated).
    const double h = out.model_ts_s, t0 = rec.t_s.front();
    const long K = static_cast<long>(std::ceil((rec.t_s.back() - t0) / h - 1e-9));
    std::vector<double> steps(static_cast<size_t>(K + 1));
    for (long k = 0; k <= K; ++k) steps[static_cast<size_t>(k)] = t0 + static_cast<double>(k) * h;
    const Eigen::MatrixXd drive = DrivingCornersAt(rec, out.drive, steps, options.tcp_offset_m);
    Eigen::VectorXd before = x0.head(3 * n), after = before;
    long k = 0;
    for (int t = 1; t < T; ++t) {
      while (k < K && steps[static_cast<size_t>(k)] + 1e-12 < rec.t_s[t]) {
        before = after;
        step_to(drive.col(k + 1), h);
        after = model.State().head(3 * n);
        ++k;
      }
      // steps[k - 1] < t_s[t] <= steps[k] (or t_s[t] at step 0)
      const double w = k == 0 ? 1.0 : std::clamp((rec.t_s[t] - steps[static_cast<size_t>(k - 1)]) / h, 0.0, 1.0);
      out.model.col(t) = (1 - w) * before + w * after;
      if (stop_at(t)) break;
    }
  }
  if (out.stopped) {
    out.t_s.resize(static_cast<size_t>(replayed));
    out.real.conservativeResize(Eigen::NoChange, replayed);
    out.model.conservativeResize(Eigen::NoChange, replayed);
    out.input.conservativeResize(Eigen::NoChange, replayed);
  }
  out.reward = recording::RowWeightedReward(out.real, out.model, out.grid);
  out.node_rmse_m = recording::NodeRmse(out.real, out.model, n);
  out.lower_corner_rmse_m = recording::LowerCornerRmse(out.real, out.model, out.grid);
  const int ll = out.grid.lower_left(), lr = out.grid.lower_right();
  {
    // The baseline is given what the model is given: the recorded upper corner, the command
    // or the TCP's.
    out.rigid_lower_corner_rmse_m = RigidLowerCornerRmse(out.real, out.input, out.grid);
    out.skill_vs_rigid = out.rigid_lower_corner_rmse_m > 0 ? 1 - out.lower_corner_rmse_m / out.rigid_lower_corner_rmse_m : 0;
    out.turning_lower_corner_rmse_m = TurningLowerCornerRmse(out.real, out.input, out.grid);
    out.skill_vs_turning =
        out.turning_lower_corner_rmse_m > 0 ? 1 - out.lower_corner_rmse_m / out.turning_lower_corner_rmse_m : 0;
  }
  for (int t = 0; t < replayed; ++t) {
    double e = 0;
    for (int k : {ll, lr}) {
      e += 0.5 * Eigen::Vector3d(out.real(k, t) - out.model(k, t), out.real(n + k, t) - out.model(n + k, t),
                                 out.real(2 * n + k, t) - out.model(2 * n + k, t)).norm();
    }
    out.lower_corner_error_m.push_back(e);
  }
  return out;
}

void WriteReplay(const std::filesystem::path& dir, const ReplayResult& r, const nlohmann::json& about) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw RuntimeError(dir.string() + ": cannot create folder: " + ec.message());
  const int n = r.grid.num_nodes();
  std::ostringstream csv;
  csv << "t_s";
  for (const char* who : {"real", "model"}) {
    for (const char* c : {"xL", "yL", "zL", "xR", "yR", "zR"}) csv << "," << who << "_" << c << "_m";
  }
  csv << ",lower_corner_error_m\n";
  char buf[64];
  for (size_t t = 0; t < r.t_s.size(); ++t) {
    std::snprintf(buf, sizeof(buf), "%.6f", r.t_s[t]);
    csv << buf;
    for (const Eigen::MatrixXd* m : {&r.real, &r.model}) {
      for (int k : {r.grid.lower_left(), r.grid.lower_right()}) {
        for (int a = 0; a < 3; ++a) {
          std::snprintf(buf, sizeof(buf), ",%.9g", (*m)(a * n + k, static_cast<Eigen::Index>(t)));
          csv << buf;
        }
      }
    }
    std::snprintf(buf, sizeof(buf), ",%.9g\n", r.lower_corner_error_m[t]);
    csv << buf;
  }
  WriteFileAtomically(dir / "replay.csv", csv.str());
  // Per node over time: the 3D error of every node at every frame (node_error.csv).
  std::ostringstream nodes;
  nodes << "t_s";
  for (int k = 0; k < n; ++k) nodes << ",node" << k << "_m";
  nodes << "\n";
  for (size_t t = 0; t < r.t_s.size(); ++t) {
    std::snprintf(buf, sizeof(buf), "%.6f", r.t_s[t]);
    nodes << buf;
    const Eigen::Index c = static_cast<Eigen::Index>(t);
    for (int k = 0; k < n; ++k) {
      const double e = Eigen::Vector3d(r.real(k, c) - r.model(k, c), r.real(n + k, c) - r.model(n + k, c),
                                       r.real(2 * n + k, c) - r.model(2 * n + k, c)).norm();
      std::snprintf(buf, sizeof(buf), ",%.6g", e);
      nodes << buf;
    }
    nodes << "\n";
  }
  WriteFileAtomically(dir / "node_error.csv", nodes.str());
  nlohmann::json j = about;
  j["reward_cm2"] = r.reward;
  j["lower_corner_rmse_m"] = r.lower_corner_rmse_m;
  j["baseline"] = {{"name", "rigid: each lower corner moves with its driving upper corner from frame 0's offset"},
                   {"lower_corner_rmse_m", r.rigid_lower_corner_rmse_m},
                   {"skill", r.skill_vs_rigid},
                   {"model_beats_baseline", r.skill_vs_rigid > 0}};
  j["turning_baseline"] = {
      {"name", "rigid, turning with the grasp: each lower corner keeps frame 0's offset to its driving upper corner "
               "in the grasp's local frame"},
      {"lower_corner_rmse_m", r.turning_lower_corner_rmse_m},
      {"skill", r.skill_vs_turning},
      {"model_beats_baseline", r.skill_vs_turning > 0}};
  j["mesh_rmse_m"] = std::sqrt(r.node_rmse_m.squaredNorm() / n);
  j["node_rmse_m"] = std::vector<double>(r.node_rmse_m.data(), r.node_rmse_m.data() + n);
  j["frames"] = r.t_s.size();
  WriteFileAtomically(dir / "replay.json", j.dump(2) + "\n");
}

}  // namespace clothmpc::runner
