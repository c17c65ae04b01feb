// `clothmpc view RUN_DIR --ros`: a run folder played onto RViz's marker topic at real time
// (docs/viewer.md "RViz"), the same markers clothmpc_wam_sim_node and robot/wam_ros publish.
#ifndef CLOTHMPC_VIEW_ROS_PLAYER_H_
#define CLOTHMPC_VIEW_ROS_PLAYER_H_

#include <filesystem>

namespace clothmpc::view {

struct RosPlayOptions {
  double speed = 1.0;              ///< 1 = real time
  double wait_for_subscriber_s = 2.0;  ///< the longest wait for a first subscriber before playing
};

/// Publishes one MarkerArray per log row (cloth from mesh_log.json when present, reference and
/// estimate points, the TCP frame) at the row's time. Returns 0, or the exit status of a stop
/// by SIGINT/SIGTERM (128 + signal). @throws InputError for a bad run folder; RuntimeError when
/// no ROS master answers.
int PlayRunOnRos(const std::filesystem::path& dir, const RosPlayOptions& options);

}  // namespace clothmpc::view

#endif  // CLOTHMPC_VIEW_ROS_PLAYER_H_
