// The markers of a running closed loop whose robot is robot/wam_ros (docs/viewer.md "RViz"):
// the observer's estimate, the reference's lower corners and the measured TCP frame, on the
// marker topic the simulator node draws the cloth on. roscpp is the plug-in's (it initialises
// it when it is created, before the run starts).
#ifndef CLOTHMPC_VIEW_RUN_MARKERS_H_
#define CLOTHMPC_VIEW_RUN_MARKERS_H_

#include <memory>

#include "clothmpc/reference/trajectory.h"
#include "clothmpc/runner/closed_loop.h"

namespace clothmpc::view {

/// A tap that publishes a MarkerArray after each step and hands every hook on to `next`.
class RunMarkers final : public runner::ForwardingTap {
 public:
  /// `reference` (not owned) must outlive the tap.
  /// @throws RuntimeError when roscpp is not initialised (no ROS plug-in in the run).
  RunMarkers(const reference::Trajectory& reference, runner::RunTap* next);
  ~RunMarkers() override;
  void RobotState(double t_s, const clothmpc_robot_state& state) override;
  void Cloth(int k, double t_s, const Eigen::VectorXd& som, const mesh::Grid& som_grid,
             const Eigen::VectorXd& estimate, const mesh::Grid& estimate_grid) override;

 private:
  struct Ros;
  const reference::Trajectory& reference_;
  clothmpc_pose tcp_{};
  std::unique_ptr<Ros> ros_;
};

}  // namespace clothmpc::view

#endif  // CLOTHMPC_VIEW_RUN_MARKERS_H_
