#include "clothmpc/runner/replay.h"

#include <cstdio>
#include <sstream>

#include "clothmpc/common/atomic_file.h"
#include "clothmpc/common/error.h"
#include "clothmpc/recording/metrics.h"

namespace clothmpc::runner {

ReplayResult Replay(loader::ModelComponent& model, const recording::Recording& rec_in) {
  ReplayResult out;
  out.grid = {model.n_rows(), model.n_cols()};
  const recording::Recording rec = recording::ToGrid(rec_in, out.grid);
  const int n = out.grid.num_nodes(), T = rec.num_frames();
  // method-notes §4.2: frame 0 with zero velocity; the rest shape of a linear model is frame 0.
  Eigen::VectorXd x0 = Eigen::VectorXd::Zero(6 * n);
  x0.head(3 * n) = rec.positions.col(0);
  model.Reset(x0);
  out.real = rec.positions;
  out.model.resize(3 * n, T);
  out.model.col(0) = x0.head(3 * n);
  out.t_s = rec.t_s;
  const int ul = out.grid.upper_left(), ur = out.grid.upper_right();
  for (int t = 1; t < T; ++t) {
    clothmpc_grasp g{};
    g.struct_size = sizeof(g);
    for (int a = 0; a < 3; ++a) {
      g.left_W[a] = rec.positions(a * n + ul, t);
      g.right_W[a] = rec.positions(a * n + ur, t);
    }
    model.Step(g, rec.t_s[t] - rec.t_s[t - 1]);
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
