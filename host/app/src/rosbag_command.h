// ROS 1 bags in the CLI (docs/ros.md): `clothmpc import --rosbag` and
// the run recorder of /output/rosbag.
#ifndef CLOTHMPC_APP_ROSBAG_COMMAND_H_
#define CLOTHMPC_APP_ROSBAG_COMMAND_H_

#include <filesystem>
#include <memory>

#include <nlohmann/json.hpp>

#include "clothmpc/runner/closed_loop.h"
#include "clothmpc/runner/experiment_spec.h"

namespace clothmpc::app {

/// Records a run into DIR/run.bag: the tap the loop calls; Finish() closes the bag and moves it
/// into place (run.bag.partial until then, so an interrupted run leaves no run.bag).
class RunBagRecorder {
 public:
  explicit RunBagRecorder(const std::filesystem::path& run_dir);
  ~RunBagRecorder();
  runner::RunTap* tap();
  /// Writes /clothmpc/settings: what `clothmpc replay-closed-loop` needs of the run
  /// (ReplaySettings: trajectory, Ts, Hp, W_V, the COM entry), so that the bag alone replays it.
  void Settings(const runner::ExperimentSpec& spec);
  /// @return the bag's path.
  std::filesystem::path Finish();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace clothmpc::app

#endif  // CLOTHMPC_APP_ROSBAG_COMMAND_H_
