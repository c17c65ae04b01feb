// What a closed-loop run produces and how it is watched: the log rows (log.csv), the KPIs
// (kpis.json, eq. KPI1 and KPI2), the taps that see a run as it happens, the run's options.
// Shared by the loop (closed_loop.h) and its units (feedback, KPI accounting, scheduler, mesh
// log), which sit below the loop and see none of it.
#ifndef CLOTHMPC_RUNNER_RUN_RESULT_H_
#define CLOTHMPC_RUNNER_RUN_RESULT_H_

#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "clothmpc/mesh/frames.h"
#include "clothmpc/mesh/mesh.h"
#include "clothmpc/sdk/abi.h"

namespace clothmpc::mpc {
struct PlanRequest;
}  // namespace clothmpc::mpc

namespace clothmpc::runner {

using Vec6 = Eigen::Matrix<double, 6, 1>;
using Vec7 = Eigen::Matrix<double, 7, 1>;  ///< x, y, z, qx, qy, qz, qw

/// One row of log.csv.
struct StepLog {
  double t_s = 0;            ///< time at the end of the step (the state y belongs to)
  int step = 0;              ///< control step k
  Vec6 reference;            ///< r_{k+1}, interleaved [xL xR yL yR zL zR]
  Vec6 output;               ///< the plant's lower corners y_{k+1}
  Vec6 command;              ///< absolute corner command sent at step k (world)
  Vec6 input_local;          ///< the applied displacement in its local frame
  Vec7 tcp_desired, tcp_actual;
  double compute_s = 0;      ///< solve time finished during this step (0 when none)
  int sequence_id = -1;      ///< which solve's sequence was applied (-1: the initial hold)
  int sequence_index = 0;    ///< which element of it
  int solver_status = -1;    ///< status of the solve that finished during this step
  int iterations = 0;
  double link_error_m = 0;   ///< | ||command_R - command_L|| - L |
  bool fallback = false;     ///< no new sequence arrived for this step
  /// Lower corners of the latest usable measurement (world, after the vision chain); NaN
  /// until the first. They stay at the last value between samples.
  Vec6 vision = Vec6::Constant(std::numeric_limits<double>::quiet_NaN());
  double vision_capture_s = std::numeric_limits<double>::quiet_NaN();
  int vision_outcome = -1;   ///< outcome of the last measurement of this step (-1: none)
  Vec6 estimate = Vec6::Constant(std::numeric_limits<double>::quiet_NaN());  ///< observer's
  int robot_clipped_total = 0;
  bool robot_stale = false;  ///< the robot reported stale feedback after this step
};

struct Kpis {
  double kpi1_m = 0;       ///< eq. (KPI1): ½(||e_L|| + ||e_R||), e = per-coordinate RMSE
  double kpi2_s = 0;       ///< eq. (KPI2): mean compute time per solve
  double kpi2_max_s = 0;
  int steps = 0;
  int solves = 0;
  int timeouts = 0;        ///< solves dropped for running past the hard limit
  int solver_failures = 0; ///< solves that returned no usable solution
  int fallback_steps = 0;  ///< steps that played an older sequence (or held)
  int held_steps = 0;      ///< steps with no sequence element left to play: the last command held
  int solver_errors = 0;   ///< solves whose plug-in call failed (also in solver_failures)
  std::string first_solver_error;  ///< the first of those messages
  int invalid_estimates = 0;  ///< solves skipped: the state estimate was not finite (also in solver_failures)
  int workspace_clamped_steps = 0;  ///< steps whose command the /controller/workspace box shortened
  /// The optimiser thread (wall clock) did not return within max(1 s, 10 x the hard limit) of
  /// the end: it was left running, the run's results are complete, and the process must end
  /// without destroying the experiment (the host exits with status 1 after writing them).
  bool solver_abandoned = false;
  /// 0, or the signal (SIGINT, SIGTERM) that stopped the run before the end of its reference:
  /// `steps` were done (the log has them), the robot was commanded to hold where it was.
  int interrupted_by = 0;
  int steps_planned = 0;  ///< the steps of the reference (= steps unless interrupted)
  double max_link_error_m = 0;
  double max_step_m = 0;   ///< largest |component| of an applied local displacement
  int feedback_accepted = 0;  ///< measurements the observer took (Algorithm 1: blended)
  int feedback_late = 0;      ///< discarded: older than Δt_max
  int feedback_far = 0;       ///< discarded: farther than Δd_max from the estimate
  int feedback_invalid = 0;   ///< discarded: NaN, wrong frame or size
  int feedback_passed = 0;    ///< passed on by a filter observer
  int vision_unusable = 0;    ///< camera samples the vision chain rejected (NaN after the fill, ...)
  int robot_clipped = 0;      ///< robot commands clipped (workspace, speed) or unreachable
  int robot_stale_steps = 0;  ///< steps after which the robot reported stale feedback (ROS watchdog)
  /// The vision chain's calibration (empty when the sensor delivers world frame).
  nlohmann::json vision = nlohmann::json::object();
  double rmse_m[6] = {0, 0, 0, 0, 0, 0};
  double wall_time_s = 0;
  double real_time_factor = 0;  ///< simulated time / wall time
};

struct RunResult {
  std::vector<StepLog> log;
  Kpis kpis;
};

/// Sees a run as it happens, on the loop thread (the bag recorder of /output/rosbag). Times are
/// the run's [s]. The default of every hook does nothing.
class RunTap {
 public:
  virtual ~RunTap() = default;
  /// The camera pose the vision chain uses, once before the first step (camera sensors only).
  virtual void CameraPose(const Eigen::Isometry3d& /*X_WC*/) {}
  /// The command sent to the robot at step k (command.t_s = k Ts).
  virtual void Command(const clothmpc_robot_command& /*command*/) {}
  /// The robot's state at the end of the step (t_s = (k + 1) Ts).
  virtual void RobotState(double /*t_s*/, const clothmpc_robot_state& /*state*/) {}
  /// A measurement as the sensor delivered it at host time t_now_s (its own frame).
  virtual void Measurement(double /*t_now_s*/, const clothmpc_measurement& /*m*/) {}
  /// A world-frame sample as the observer gets it (after the vision chain for a camera).
  virtual void WorldSample(double /*t_now_s*/, const clothmpc_measurement& /*m*/) {}
  /// The cloth after step k (t_s = (k + 1) Ts): the SOM's state on `som_grid` and the
  /// observer's estimate on `estimate_grid`, each 6N [positions; velocities], world frame.
  virtual void Cloth(int /*k*/, double /*t_s*/, const Eigen::VectorXd& /*som*/, const mesh::Grid& /*som_grid*/,
                     const Eigen::VectorXd& /*estimate*/, const mesh::Grid& /*estimate_grid*/) {}
};

/// A tap that hands every hook on to `next` (may be null): the base of taps that are chained,
/// e.g. the mesh log in front of the bag recorder. A subclass overrides what it looks at and
/// calls the base there too.
class ForwardingTap : public RunTap {
 public:
  explicit ForwardingTap(RunTap* next) : next_(next) {}
  void CameraPose(const Eigen::Isometry3d& X_WC) override {
    if (next_ != nullptr) next_->CameraPose(X_WC);
  }
  void Command(const clothmpc_robot_command& command) override {
    if (next_ != nullptr) next_->Command(command);
  }
  void RobotState(double t_s, const clothmpc_robot_state& state) override {
    if (next_ != nullptr) next_->RobotState(t_s, state);
  }
  void Measurement(double t_now_s, const clothmpc_measurement& m) override {
    if (next_ != nullptr) next_->Measurement(t_now_s, m);
  }
  void WorldSample(double t_now_s, const clothmpc_measurement& m) override {
    if (next_ != nullptr) next_->WorldSample(t_now_s, m);
  }
  void Cloth(int k, double t_s, const Eigen::VectorXd& som, const mesh::Grid& som_grid, const Eigen::VectorXd& estimate,
             const mesh::Grid& estimate_grid) override {
    if (next_ != nullptr) next_->Cloth(k, t_s, som, som_grid, estimate, estimate_grid);
  }

 private:
  RunTap* next_;
};

struct RunOptions {
  bool progress = false;
  RunTap* tap = nullptr;  ///< not owned; may be null
  /// When set, every request handed to the optimiser is appended here (benchmarks replay
  /// them; tests inspect them).
  std::vector<mpc::PlanRequest>* record_requests = nullptr;
  /// Asked once per control step; a non-zero result (the signal number, see
  /// clothmpc::InterruptSignal) stops the loop before the next step: the robot is commanded
  /// to hold its actual pose and the run ends with the steps done (Kpis::interrupted_by).
  int (*interrupt)() = nullptr;
};

/// Tracking KPIs (eq. KPI1) over every sample of the run: the initial error `initial_error`
/// (y_0 - r_0, t = 0) and each logged step. The authors' MATLAB KPI includes the initial
/// sample; with it sim_lin_traj6 gives 1.18560 mm, without it 1.18645 mm.
void ComputeTrackingKpis(const Vec6& initial_error, const std::vector<StepLog>& log, Kpis& kpis);

}  // namespace clothmpc::runner

#endif  // CLOTHMPC_RUNNER_RUN_RESULT_H_
