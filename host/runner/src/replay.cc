#include "clothmpc/runner/replay.h"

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
  if (drive == Drive::kCommand) return SampleTrack(*rec.grasp, rec.t_s);
  // The TCP through the rigid bar: its width is the cloth's at frame 0 (the bar holds it).
  const Eigen::Vector3d l0(rec.positions(ul, 0), rec.positions(n + ul, 0), rec.positions(2 * n + ul, 0));
  const Eigen::Vector3d r0(rec.positions(ur, 0), rec.positions(n + ur, 0), rec.positions(2 * n + ur, 0));
  const double width = (r0 - l0).norm();
  const Eigen::MatrixXd pose = SampleTrack(*rec.tcp, rec.t_s);  // linear in the quaternion, renormalised
  for (int t = 0; t < T; ++t) {
    Eigen::Quaterniond q(pose(6, t), pose(3, t), pose(4, t), pose(5, t));
    q.normalize();
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = q.toRotationMatrix();
    X.translation() = pose.col(t).head<3>();
    const mesh::CornerPair c = mesh::CornersFromTcp(X, width, tcp_offset_m);
    u.col(t) << c.left_W, c.right_W;
  }
  return u;
}

ReplayResult Replay(loader::ModelComponent& model, const recording::Recording& rec_in, const ReplayOptions& options) {
  ReplayResult out;
  out.grid = {model.n_rows(), model.n_cols()};
  const recording::Recording rec = recording::ToGrid(rec_in, out.grid);
  const int n = out.grid.num_nodes(), T = rec.num_frames();
  out.drive = ResolveDrive(rec, options.drive);
  out.input = DrivingCorners(rec, out.drive, options.tcp_offset_m);
  // method-notes §4.2: frame 0 with zero velocity; the rest shape of a linear model is frame 0.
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
  // Uniform samples: every step is the recording's step exactly (differences of the rounded
  // times would differ from it in the last bits, and a stiff model amplifies that).
  const double uniform = rec.UniformStep();
  for (int t = 1; t < T; ++t) {
    clothmpc_grasp g{};
    g.struct_size = sizeof(g);
    for (int a = 0; a < 3; ++a) {
      g.left_W[a] = out.input(a, t);
      g.right_W[a] = out.input(3 + a, t);
    }
    model.Step(g, uniform > 0 ? uniform : rec.t_s[t] - rec.t_s[t - 1]);
    out.model.col(t) = model.State().head(3 * n);
  }
  out.reward = recording::RowWeightedReward(out.real, out.model, out.grid);
  out.node_rmse_m = recording::NodeRmse(out.real, out.model, n);
  out.lower_corner_rmse_m = recording::LowerCornerRmse(out.real, out.model, out.grid);
  const int ll = out.grid.lower_left(), lr = out.grid.lower_right();
  for (int t = 0; t < T; ++t) {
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
  j["mesh_rmse_m"] = std::sqrt(r.node_rmse_m.squaredNorm() / n);
  j["node_rmse_m"] = std::vector<double>(r.node_rmse_m.data(), r.node_rmse_m.data() + n);
  j["frames"] = r.t_s.size();
  WriteFileAtomically(dir / "replay.json", j.dump(2) + "\n");
}

}  // namespace clothmpc::runner
