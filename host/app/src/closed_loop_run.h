// A recorded real closed-loop run for `clothmpc replay-closed-loop`: opened as named (a run
// folder of the data pack's layout, a clothmpc run folder, an imported recording or a ROS 1 bag)
// with the settings it carries, its commands and vision states, and written as a bag.
#ifndef CLOTHMPC_APP_CLOSED_LOOP_RUN_H_
#define CLOTHMPC_APP_CLOSED_LOOP_RUN_H_

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "clothmpc/config/config.h"
#include "clothmpc/loader/components.h"
#include "clothmpc/rosbag_io/bag.h"
#include "clothmpc/runner/closed_loop_replay.h"
#include "clothmpc/runner/experiment_spec.h"

namespace clothmpc::app {

/// A run as named on the command line: its messages and the settings it carries.
struct RunSource {
  std::string name;   ///< the default output folder's name
  std::string label;  ///< the path as named (errors)
  std::unique_ptr<rosbag_io::MessageSource> messages;
  std::vector<config::Override> recorded;
  std::string bag;  ///< the bag file it was read from, if any
};

/// A run's messages, times in integer nanoseconds as recorded.
struct RawCommand {
  int64_t stamp_ns = 0;
  double p[3] = {0, 0, 0}, q[4] = {0, 0, 0, 1};  ///< q: x, y, z, w
};

struct RawState {
  int64_t rec_ns = 0, stamp_ns = 0;
  int n = 0;
  std::vector<double> states;  ///< 6 n², float32 values: positions then velocities
};

struct RawRun {
  std::vector<RawCommand> commands;
  std::vector<RawState> states;
};

/// The settings a run records for its replay, by the pointer a --set names: the trajectory, T_s,
/// H_p, W_V (when its observer has one, a B-SOM) and the COM entry. run.bag's /clothmpc/settings
/// and a clothmpc run folder's replay both take them from the run's spec.
std::vector<std::pair<std::string, nlohmann::json>> ReplaySettings(const runner::ExperimentSpec& spec);

/// RUN as named, never replaced by the data pack's copy: a run folder of the pack's layout (inside
/// the pack with its closed_loop/index.csv settings), a clothmpc run folder (config.resolved.json,
/// run.bag), an imported recording's replay/ folder, or a ROS 1 bag.
/// @throws InputError naming what was expected.
RunSource OpenRun(const std::string& named);

/// The run's overrides: what it carries, then the user's --set (which win); every required
/// setting must be among them.
std::vector<config::Override> Overrides(const RunSource& run, const std::vector<std::string>& user_sets);

/// The run's commands (u_TCP) and vision states (state_SOM); `label` names the run in errors.
RawRun ReadRawRun(const rosbag_io::MessageSource& m, const std::string& label);

/// Times relative to the first command's stamp. The stamps are taken as doubles before the
/// difference, as the pack's CSV was read when the table of docs/recordings.md was made (a stamp of 2021 has
/// a 256 ns resolution as a double): the same run gives the same numbers from either form.
runner::ClosedLoopRecording ToRecording(const RawRun& raw);

/// A model entry with the model's parameters written out (model/linear_com: its LUT row), so
/// that it no longer needs the file they were looked up in. Other models' entries are kept.
nlohmann::json WithParameters(nlohmann::json entry, const loader::ModelComponent& model);

/// --write-bag: the run's commands, vision states and settings with the project's bag writer, the
/// epoch at the first command's stamp so that every recorded time comes back to the nanosecond.
void WriteRunBag(const RawRun& raw, const std::vector<config::Override>& settings, const std::filesystem::path& file);

}  // namespace clothmpc::app

#endif  // CLOTHMPC_APP_CLOSED_LOOP_RUN_H_
