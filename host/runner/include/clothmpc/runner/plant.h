// The plant of the closed loop (the paper's Fig. "closed-loop control scheme", right-hand
// side): robot -> grasp -> SOM (the simulated cloth) -> sensor, with the disturbances that act
// on it. One implementation for `clothmpc run` and for clothmpc_wam_sim_node, so that an
// experiment gives the same trajectory through either.
#ifndef CLOTHMPC_RUNNER_PLANT_H_
#define CLOTHMPC_RUNNER_PLANT_H_

#include <memory>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "clothmpc/mesh/frames.h"
#include "clothmpc/mesh/mesh.h"
#include "clothmpc/runner/experiment.h"

namespace clothmpc::runner {

/// A disturbance the plant applies to the SOM (the camera blocking is not one: it is the
/// sensor's injected occluder).
class PlantEffect {
 public:
  virtual ~PlantEffect() = default;
  /// Acts on `som` (grid `grid`) before its step from time t_s [s].
  virtual void BeforeSomStep(double t_s, loader::ModelComponent& som, const mesh::Grid& grid) = 0;
};

/// The wind of /disturbances/wind: pressure drag on each node's
/// share a_i = area / N of the cloth, along the local normal n from central differences of the
/// current mesh, F_i = ½ ρ C_d a_i (w·n)|w·n| n, in [t_start_s, t_end_s) (the cloth's own
/// velocity is neglected: a steady wind much faster than the cloth). Null for a zero velocity.
std::unique_ptr<PlantEffect> MakeWind(const WindSpec& wind, double cloth_area_m2);

/// The plant effects of the experiment's /disturbances (the wind).
std::vector<std::unique_ptr<PlantEffect>> PlantEffectsOf(const Experiment& ex);

/// The robot command of the corners `corners` at time t_s: the TCP of the rigid piece
/// (`tcp_offset_m` above the corners' midpoint) and the grasp.
clothmpc_robot_command CommandFromCorners(const mesh::CornerPair& corners, double t_s, double tcp_offset_m);

/// The robot command of a TCP pose (what a ROS client publishes): the grasp is the corners of
/// the rigid piece of `width_m` at that pose.
clothmpc_robot_command CommandFromTcp(const clothmpc_pose& X_WT, double t_s, double width_m, double tcp_offset_m);

/// Robot + SOM + sensor + the plant effects of one experiment. Not thread-safe; uses the
/// experiment's components, which it does not own.
class Plant {
 public:
  Plant(Experiment& ex, std::vector<std::unique_ptr<PlantEffect>> effects);

  /// The start of every run: the cloth flat and vertical with its lower corners on r_0, the arm
  /// at the TCP of its upper corners. Resets the SOM and the robot; returns the command the
  /// robot was reset to.
  clothmpc_robot_command Reset(double tcp_offset_m);

  /// One control step: the robot takes `command` (sent at k Ts) and moves for Ts, the effects
  /// act and the SOM steps with the robot's grasp, and the sensor sees the cloth at (k + 1) Ts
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
  std::vector<std::unique_ptr<PlantEffect>> effects_;
  mesh::Grid grid_;
  Eigen::VectorXd x0_, x_;
  clothmpc_robot_state robot_{};
};

}  // namespace clothmpc::runner

#endif  // CLOTHMPC_RUNNER_PLANT_H_
