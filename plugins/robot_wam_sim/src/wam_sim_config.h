// Reading the robot/wam_sim component entry (JSON) into WamSimOptions, and its JSON schema.
// Split from the plug-in so that tests (and a ROS node) can read the same entries.
#ifndef CLOTHMPC_WAM_SIM_WAM_SIM_CONFIG_H_
#define CLOTHMPC_WAM_SIM_WAM_SIM_CONFIG_H_

#include <nlohmann/json.hpp>

#include "wam_sim.h"

namespace clothmpc::wam {

/// The plug-in's name, the prefix of every message.
constexpr const char* kPluginName = "robot/wam_sim";

/// The JSON schema of the component entry (descriptor params_schema_json). Its defaults equal
/// WamSimOptions{} / EntryOptions{} (pinned by a test).
const char* EntrySchema();

/// What the entry holds besides the simulator options.
struct EntryOptions {
  WamSimOptions sim;
  double tcp_offset_m = 0.09;  ///< the rigid piece Δh (docs/method.md §1.7)
  double width_m = 0.0;        ///< 0: the context's cloth_width_m, else the initial grasp's
};

/// Reads and checks the entry ("plugin" is allowed and ignored). Missing keys take defaults.
/// @throws std::invalid_argument "robot/wam_sim: /ik/damping = -1; expected a number > 0" for
/// unknown keys, wrong types and out-of-range values.
EntryOptions ReadEntry(const nlohmann::json& entry);

}  // namespace clothmpc::wam

#endif  // CLOTHMPC_WAM_SIM_WAM_SIM_CONFIG_H_
