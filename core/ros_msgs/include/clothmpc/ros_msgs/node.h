// roscpp once per process, and the run's time base. Header-only: every plug-in that speaks ROS
// compiles its own copy, and roscpp itself (one shared library per process) holds the state, so
// the first plug-in to call InitOnce names the node and the others join it.
#ifndef CLOTHMPC_ROS_MSGS_NODE_H_
#define CLOTHMPC_ROS_MSGS_NODE_H_

#include <cinttypes>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>
#include <ros/callback_queue.h>
#include <ros/master.h>
#include <ros/param.h>
#include <ros/ros.h>

#include "clothmpc/ros_msgs/topics.h"

namespace clothmpc::ros_msgs {

/// Initialises roscpp for this process unless it already is (ros::init with no signal handler:
/// the host owns SIGINT), then checks that the master answers.
/// @throws std::runtime_error "<who>: no ROS master at <uri> ..." when it does not.
inline void InitOnce(const std::string& node_name, bool anonymous, const std::string& who) {
  if (!ros::isInitialized()) {
    int argc = 0;
    uint32_t options = ros::init_options::NoSigintHandler;
    if (anonymous) options |= ros::init_options::AnonymousName;
    ros::init(argc, nullptr, node_name, options);
  }
  // ros::master::check() does not retry: a missing master fails here, at create, instead of
  // blocking the first advertise forever.
  if (!ros::master::check()) {
    const char* uri = std::getenv("ROS_MASTER_URI");
    throw std::runtime_error(who + ": no ROS master at " + (uri ? std::string(uri) : ros::master::getURI()) +
                             " (ROS_MASTER_URI); start roscore or rosmaster --core first (ROS 1 comes "
                             "with tools/setup)");
  }
}

/// InitOnce, then a node handle of the plug-in `who` whose callbacks go to `queue`: each ROS
/// plug-in spins its own queue in its own calls, so no callback runs behind the host's back.
/// @throws std::runtime_error as InitOnce (the SDK's adapter reports it as the create's error).
inline std::unique_ptr<ros::NodeHandle> NodeHandleOn(ros::CallbackQueue* queue,
                                                     const std::string& node_name, bool anonymous,
                                                     const std::string& who) {
  InitOnce(node_name, anonymous, who);
  auto nh = std::make_unique<ros::NodeHandle>();
  nh->setCallbackQueue(queue);
  return nh;
}

/// `config` with the top-level defaults of `schema_text` (a plug-in's JSON schema) filled in:
/// the host fills every default before create, a caller of the bare C vtable may not.
inline nlohmann::json WithSchemaDefaults(const nlohmann::json& config, const std::string& schema_text) {
  nlohmann::json c = config.is_object() ? config : nlohmann::json::object();
  const nlohmann::json schema = nlohmann::json::parse(schema_text);
  for (auto it = schema["properties"].begin(); it != schema["properties"].end(); ++it) {
    if (!c.contains(it.key()) && it.value().contains("default")) c[it.key()] = it.value()["default"];
  }
  return c;
}

/// "sec.nsec" (nine digits): how a ROS time is stored in a string parameter, exactly.
inline std::string TimeText(const ros::Time& t) {
  char buf[48];
  std::snprintf(buf, sizeof(buf), "%" PRIu32 ".%09" PRIu32, t.sec, t.nsec);
  return buf;
}

/// Parses TimeText's output; false when `text` is not of that form.
inline bool ParseTimeText(const std::string& text, ros::Time* t) {
  const size_t dot = text.find('.');
  if (dot == std::string::npos || dot == 0 || text.size() - dot - 1 != 9) return false;
  char* end = nullptr;
  const unsigned long sec = std::strtoul(text.c_str(), &end, 10);
  if (end != text.c_str() + dot) return false;
  const unsigned long nsec = std::strtoul(text.c_str() + dot + 1, &end, 10);
  if (*end != '\0' || nsec >= 1000000000ul) return false;
  *t = ros::Time(static_cast<uint32_t>(sec), static_cast<uint32_t>(nsec));
  return true;
}

/// Seconds from `epoch` to `t`, exact to the nanosecond (ros::Duration is integer).
inline double SecondsSince(const ros::Time& t, const ros::Time& epoch) { return (t - epoch).toSec(); }

/// The ROS time of run time t_s (rounded to the nanosecond).
inline ros::Time AtRunTime(const ros::Time& epoch, double t_s) {
  return t_s >= 0 ? epoch + ros::Duration(t_s) : epoch - ros::Duration(-t_s);
}

}  // namespace clothmpc::ros_msgs

#endif  // CLOTHMPC_ROS_MSGS_NODE_H_
