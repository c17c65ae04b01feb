#include "clothmpc/runner/plant.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "clothmpc/runner/closed_loop.h"

namespace clothmpc::runner {
namespace {

class Wind final : public PlantEffect {
 public:
  Wind(const Eigen::Vector3d& velocity, double t_start_s, double t_end_s, double pressure_factor, double area_m2)
      : velocity_(velocity), t_start_s_(t_start_s), t_end_s_(t_end_s), pressure_factor_(pressure_factor),
        area_m2_(area_m2) {}

  void BeforeSomStep(double t_s, loader::ModelComponent& som, const mesh::Grid& grid) override {
    if (t_s >= t_start_s_ && t_s < t_end_s_) {
      som.SetExternalForce(Force(som.State(), grid));
      on_ = true;
    } else if (on_) {
      som.SetExternalForce(Eigen::VectorXd::Zero(3 * grid.num_nodes()));
      on_ = false;
    }
  }

 private:
  Eigen::VectorXd Force(const Eigen::VectorXd& x, const mesh::Grid& g) const {
    const int n = g.num_nodes();
    Eigen::VectorXd f = Eigen::VectorXd::Zero(3 * n);
    const double a_i = area_m2_ / n;
    for (int r = 0; r < g.n_rows; ++r) {
      for (int c = 0; c < g.n_cols; ++c) {
        const int k = r * g.n_cols + c;
        auto node = [&](int rr, int cc) { return mesh::NodePosition(x, n, rr * g.n_cols + cc); };
        const Eigen::Vector3d tc = node(r, std::min(c + 1, g.n_cols - 1)) - node(r, std::max(c - 1, 0));
        const Eigen::Vector3d tr = node(std::min(r + 1, g.n_rows - 1), c) - node(std::max(r - 1, 0), c);
        const Eigen::Vector3d nn = tc.cross(tr);
        if (!(nn.norm() > 1e-12)) continue;
        const Eigen::Vector3d nrm = nn.normalized();
        const double wn = velocity_.dot(nrm);
        const Eigen::Vector3d F = pressure_factor_ * a_i * wn * std::abs(wn) * nrm;
        for (int a = 0; a < 3; ++a) f[a * n + k] = F[a];
      }
    }
    return f;
  }

  Eigen::Vector3d velocity_;
  double t_start_s_, t_end_s_, pressure_factor_, area_m2_;
  bool on_ = false;
};

}  // namespace

std::unique_ptr<PlantEffect> MakeWind(const WindSpec& w, double cloth_area_m2) {
  if (!(w.velocity_m_per_s.norm() > 0)) return nullptr;
  const double pressure_factor = 0.5 * w.air_density_kg_per_m3 * w.drag_coefficient;
  return std::make_unique<Wind>(w.velocity_m_per_s, w.t_start_s, w.t_end_s, pressure_factor, cloth_area_m2);
}

std::vector<std::unique_ptr<PlantEffect>> PlantEffectsOf(const Experiment& ex) {
  std::vector<std::unique_ptr<PlantEffect>> effects;
  if (auto wind = MakeWind(ex.spec.disturbances.wind, ex.cloth_width_m * ex.cloth_width_m)) {
    effects.push_back(std::move(wind));
  }
  return effects;
}

clothmpc_robot_command CommandFromCorners(const mesh::CornerPair& corners, double t_s, double tcp_offset_m) {
  clothmpc_robot_command c{};
  c.struct_size = sizeof(c);
  c.X_WT = ToSdkPose(mesh::TcpFromCorners(corners, tcp_offset_m));
  c.grasp = ToSdkGrasp(corners);
  c.t_s = t_s;
  return c;
}

clothmpc_robot_command CommandFromTcp(const clothmpc_pose& X_WT, double t_s, double width_m, double tcp_offset_m) {
  clothmpc_robot_command c{};
  c.struct_size = sizeof(c);
  c.X_WT = X_WT;
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() =
      Eigen::Quaterniond(X_WT.q_xyzw[3], X_WT.q_xyzw[0], X_WT.q_xyzw[1], X_WT.q_xyzw[2]).normalized().toRotationMatrix();
  X.translation() = Eigen::Vector3d(X_WT.p_W[0], X_WT.p_W[1], X_WT.p_W[2]);
  c.grasp = ToSdkGrasp(mesh::CornersFromTcp(X, width_m, tcp_offset_m));
  c.t_s = t_s;
  return c;
}

Plant::Plant(Experiment& ex, std::vector<std::unique_ptr<PlantEffect>> effects)
    : ex_(ex), effects_(std::move(effects)), grid_{ex.som->n_rows(), ex.som->n_cols()} {}

clothmpc_robot_command Plant::Reset(double tcp_offset_m) {
  const mesh::CornerPair lower0 = mesh::Deinterleave(ex_.trajectory.rows[0]);
  x0_ = mesh::InitialStateFromLowerCorners(grid_, lower0.left_W, lower0.right_W);
  x_ = x0_;
  ex_.som->Reset(x0_);
  const int n = grid_.num_nodes();
  const mesh::CornerPair upper{mesh::NodePosition(x0_, n, grid_.upper_left()),
                               mesh::NodePosition(x0_, n, grid_.upper_right())};
  const clothmpc_robot_command init = CommandFromCorners(upper, 0.0, tcp_offset_m);
  ex_.robot->Reset(init);
  robot_ = ex_.robot->State();
  return init;
}

const clothmpc_robot_state& Plant::Step(const clothmpc_robot_command& command, int k) {
  const double t_k = k * ex_.ts_s, t_next = (k + 1) * ex_.ts_s;
  ex_.robot->Command(command);
  ex_.robot->Advance(ex_.ts_s);
  robot_ = ex_.robot->State();
  for (const std::unique_ptr<PlantEffect>& e : effects_) e->BeforeSomStep(t_k, *ex_.som, grid_);
  ex_.som->Step(robot_.grasp, ex_.ts_s);
  x_ = ex_.som->State();
  clothmpc_cloth_view view{};
  view.struct_size = sizeof(view);
  view.n_rows = grid_.n_rows;
  view.n_cols = grid_.n_cols;
  view.state = x_.data();
  view.t_s = t_next;
  ex_.sensor->Sense(view, &robot_.X_WT);
  return robot_;
}

}  // namespace clothmpc::runner
