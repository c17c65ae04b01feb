// The project's controller and observer on a recorded real closed-loop run
// (docs/recordings.md, "Replay of the real closed-loop runs"): the recorded vision stream is fed to the
// observer at the times it reached the authors' node, the MPC plans every Ts from the
// estimate, and the commands it would have sent are set beside the recorded u_TCP.
#ifndef CLOTHMPC_RUNNER_CLOSED_LOOP_REPLAY_H_
#define CLOTHMPC_RUNNER_CLOSED_LOOP_REPLAY_H_

#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "clothmpc/runner/experiment.h"

namespace clothmpc::runner {

/// One recorded vision state (world frame, canonical order, the experiment's B-SOM size).
struct RecordedVision {
  double capture_s = 0;   ///< its stamp, relative to the first command
  double delivery_s = 0;  ///< when the node received it, same origin
  Eigen::VectorXd positions, velocities;  ///< 3N each
};

/// One recorded command (u_TCP).
struct RecordedCommand {
  double t_s = 0;  ///< stamp relative to the first command
  Eigen::Isometry3d X_WT = Eigen::Isometry3d::Identity();
};

struct ClosedLoopRecording {
  int n_rows = 0, n_cols = 0;           ///< the vision state's mesh
  std::vector<RecordedVision> vision;   ///< by delivery time
  std::vector<RecordedCommand> commands;  ///< row k targets reference row k
};

/// Per control step.
struct ReplayStep {
  double t_s = 0;
  Eigen::Vector3d ours_p = Eigen::Vector3d::Zero(), recorded_p = Eigen::Vector3d::Zero();
  double orientation_error_rad = 0;
  Eigen::Matrix<double, 6, 1> estimate_lower = Eigen::Matrix<double, 6, 1>::Zero();  ///< B-SOM lower corners
  Eigen::Matrix<double, 6, 1> vision_lower = Eigen::Matrix<double, 6, 1>::Zero();    ///< latest delivered sample
  Eigen::Matrix<double, 6, 1> reference = Eigen::Matrix<double, 6, 1>::Zero();
  int feedback_outcome = -1;  ///< of the last sample delivered this step (-1 none)
  double compute_s = 0;
  bool solved = false;
};

struct ClosedLoopReplayResult {
  std::vector<ReplayStep> steps;
  double tcp_position_rmse_m = 0, tcp_position_max_m = 0, tcp_orientation_rmse_deg = 0;
  /// The largest | |p_R - p_L| - L | of our commanded corners (the rigid link, L the cloth's width).
  double max_link_error_m = 0;
  /// The recorded commands lag a synchronous controller (the authors' optimiser ran in its
  /// own process and its sequences were applied on reception): the shift of the recorded
  /// commands, in steps, that best matches ours (0..2 s searched), and the RMSE there.
  int best_lag_steps = 0;
  double tcp_position_rmse_at_best_lag_m = 0;
  /// The estimate's lower corners against each vision sample when it arrives (before it is
  /// blended in): how well the B-SOM predicted what the camera then saw.
  double estimate_vs_vision_rmse_m = 0;
  int vision_samples = 0, accepted = 0, late = 0, far = 0, invalid = 0, solver_failures = 0;
  int dropped_solves = 0;  ///< solves past the hard limit (a modelled solve time at or above it)
  double kpi2_s = 0;
};

/// Runs the replay with the experiment's COM, solver and observer (its SOM, robot and sensor
/// are not used: the plant is the recording). The controller solves synchronously every step,
/// as the authors' single-process node; the commands are compared step by step.
ClosedLoopReplayResult ReplayClosedLoop(Experiment& ex, const ClosedLoopRecording& rec);

}  // namespace clothmpc::runner

#endif  // CLOTHMPC_RUNNER_CLOSED_LOOP_REPLAY_H_
