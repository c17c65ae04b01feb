// The feedback path of the closed loop (the paper's Fig. "closed-loop control scheme", bottom):
// sensor samples -> vision chain (a camera's raw meshes into world frame) -> observer, and the
// estimate the controller plans from.
#ifndef CLOTHMPC_RUNNER_FEEDBACK_H_
#define CLOTHMPC_RUNNER_FEEDBACK_H_

#include <limits>
#include <memory>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "clothmpc/mesh/mesh.h"
#include "clothmpc/runner/run_result.h"
#include "clothmpc/runner/kpi_accumulator.h"
#include "clothmpc/runner/plant.h"

namespace clothmpc::vision {
class VisionChain;
}

namespace clothmpc::runner {

/// Storage for one measurement (positions and velocities of up to `nodes` nodes): every sample
/// of the feedback path lives in one of these, handed out as the SDK's view.
class MeasurementBuffer {
 public:
  explicit MeasurementBuffer(int nodes = 0) : positions_(3 * nodes), velocities_(3 * nodes) {}
  /// An empty measurement that writes into this buffer (valid while the buffer lives).
  clothmpc_measurement View();

 private:
  std::vector<double> positions_, velocities_;
};

/// The vision chain (for a camera) and the observer of one experiment. Not thread-safe.
class Feedback {
 public:
  /// Resets the observer at the SOM's start `x_som0` (plus /disturbances/observer_offset_m) and,
  /// for a camera sensor, sets up the vision chain's camera pose (given, the authors' default,
  /// or calibrated: docs/simulation.md), with the robot held at `init`.
  /// @throws InputError for a bad /vision/camera_pose; RuntimeError when the calibration has no
  ///         usable sample.
  Feedback(Experiment& ex, const Eigen::VectorXd& x_som0, const mesh::Grid& som_grid,
           const clothmpc_robot_command& init, double tcp_offset_m, RunTap* tap);
  ~Feedback();

  /// The observer's prediction with the applied grasp, to time t_s.
  void Predict(const clothmpc_grasp& grasp, double t_s);

  /// Every sample the plant's sensor delivered by t_now_s, through the vision chain, corrected
  /// into the observer; counts each outcome. Returns the outcome of the last one (-1: none).
  int Correct(Plant& plant, double t_now_s, KpiAccumulator& kpis);

  /// The observer's estimate (grid()).
  Eigen::VectorXd Estimate() const;
  const mesh::Grid& grid() const { return grid_; }
  /// True when the observer is an estimator (the B-SOM), false for a filter or none.
  bool estimator() const { return estimator_; }
  /// The lower corners of the latest usable world sample (NaN until the first) and its capture time.
  const Vec6& last_vision() const { return last_vision_; }
  double last_vision_capture_s() const { return last_vision_capture_s_; }
  /// The vision chain's camera pose and calibration (kpis.json "vision"; empty without a camera).
  const nlohmann::json& vision_info() const { return vision_info_; }

 private:
  void SetUpVision(const Eigen::VectorXd& x_som0, const mesh::Grid& som_grid, const clothmpc_robot_command& init,
                   double tcp_offset_m);

  Experiment& ex_;
  RunTap* tap_;
  mesh::Grid grid_;
  bool estimator_ = false;
  MeasurementBuffer sensed_, world_, filtered_;
  std::unique_ptr<vision::VisionChain> vision_;
  nlohmann::json vision_info_ = nlohmann::json::object();
  Vec6 last_vision_ = Vec6::Constant(std::numeric_limits<double>::quiet_NaN());
  double last_vision_capture_s_ = std::numeric_limits<double>::quiet_NaN();
};

}  // namespace clothmpc::runner

#endif  // CLOTHMPC_RUNNER_FEEDBACK_H_
