#include "clothmpc/runner/plant.h"

#include <algorithm>
#include <cmath>
#include <utility>


namespace clothmpc::runner {
clothmpc_grasp ToSdkGrasp(const mesh::CornerPair& c) {
  clothmpc_grasp g{};
  g.struct_size = sizeof(g);
  for (int a = 0; a < 3; ++a) {
    g.left_W[a] = c.left_W[a];
    g.right_W[a] = c.right_W[a];
  }
  return g;
}

clothmpc_pose ToSdkPose(const Eigen::Isometry3d& X) {
  clothmpc_pose p{};
  p.struct_size = sizeof(p);
  const Eigen::Quaterniond q(X.linear());
  for (int a = 0; a < 3; ++a) p.p_W[a] = X.translation()[a];
  p.q_xyzw[0] = q.x();
  p.q_xyzw[1] = q.y();
  p.q_xyzw[2] = q.z();
  p.q_xyzw[3] = q.w();
  return p;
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

Plant::Plant(Experiment& ex) : ex_(ex), grid_{ex.som->n_rows(), ex.som->n_cols()} {}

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
  const double t_next = (k + 1) * ex_.ts_s;
  ex_.robot->Command(command);
  ex_.robot->Advance(ex_.ts_s);
  robot_ = ex_.robot->State();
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
