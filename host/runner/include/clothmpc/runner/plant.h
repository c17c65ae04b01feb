// The plant of the closed loop (the paper's Fig. "closed-loop control scheme", right-hand
// side): robot -> grasp -> SOM (the simulated cloth) -> sensor. One implementation for `clothmpc run` and for clothmpc_wam_sim_node, so that an
// experiment gives the same trajectory through either.
#ifndef CLOTHMPC_RUNNER_PLANT_H_
#define CLOTHMPC_RUNNER_PLANT_H_

#include <memory>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "clothmpc/mesh/frames.h"
#include "clothmpc/mesh/mesh.h"
#include "clothmpc/runner/experiment.h"

namespace clothmpc::runner {

/// The SDK's pose (position [m], unit quaternion x, y, z, w) of `X`: what the loop commands a
/// robot with and what the ROS simulator node publishes.
clothmpc_pose ToSdkPose(const Eigen::Isometry3d& X);

/// The SDK's grasp (the two upper corners, world frame [m]) of a corner pair.
clothmpc_grasp ToSdkGrasp(const mesh::CornerPair& corners);

/// The robot command of the corners `corners` at time t_s: the TCP of the rigid piece
/// (`tcp_offset_m` above the corners' midpoint) and the grasp.
clothmpc_robot_command CommandFromCorners(const mesh::CornerPair& corners, double t_s, double tcp_offset_m);

/// The robot command of a TCP pose (what a ROS client publishes): the grasp is the corners of
/// the rigid piece of `width_m` at that pose.
clothmpc_robot_command CommandFromTcp(const clothmpc_pose& X_WT, double t_s, double width_m, double tcp_offset_m);

/// Robot + SOM + sensor of one experiment. The disturbances act through the components that
/// model them (the wind is an effect of the SOM, pushes the robot's, camera blocking the
/// sensor's occluders: experiment.h). Not thread-safe; uses the experiment's components, which
/// it does not own.
class Plant {
 public:
  explicit Plant(Experiment& ex);

  /// The start of every run: the cloth flat and vertical with its lower corners on r_0, the arm
  /// at the TCP of its upper corners. Resets the SOM and the robot; returns the command the
  /// robot was reset to.
  clothmpc_robot_command Reset(double tcp_offset_m);

  /// One control step: the robot takes `command` (sent at k Ts) and moves for Ts, the SOM
  /// steps with the robot's grasp, and the sensor sees the cloth at (k + 1) Ts
  /// (its samples are then Poll()ed).
  const clothmpc_robot_state& Step(const clothmpc_robot_command& command, int k);

  /// The next sample the sensor delivers by t_now_s (false: none).
  bool Poll(double t_now_s, clothmpc_measurement& m) { return ex_.sensor->Poll(t_now_s, m); }

  const Eigen::VectorXd& initial_cloth() const { return x0_; }
  const Eigen::VectorXd& cloth() const { return x_; }  ///< the SOM's state after the last step
  const clothmpc_robot_state& robot() const { return robot_; }
  const mesh::Grid& grid() const { return grid_; }

 private:
  Experiment& ex_;
  mesh::Grid grid_;
  Eigen::VectorXd x0_, x_;
  clothmpc_robot_state robot_{};
};

}  // namespace clothmpc::runner

#endif  // CLOTHMPC_RUNNER_PLANT_H_
