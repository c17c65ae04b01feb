// One ROS master and one roscpp for a whole test process: roscpp is initialised once per
// process, so the node handle lives as long as the process and roscpp never shuts down between
// tests. Register it once per test binary:
//   const auto* const kEnv = ::testing::AddGlobalTestEnvironment(new RosEnvironment("my_test"));
#ifndef CLOTHMPC_TESTS_ROS_SUPPORT_ROS_ENVIRONMENT_H_
#define CLOTHMPC_TESTS_ROS_SUPPORT_ROS_ENVIRONMENT_H_

#include <string>

#include <gtest/gtest.h>
#include <ros/ros.h>

#include "loopback_master.h"

namespace clothmpc::testing {

class RosEnvironment : public ::testing::Environment {
 public:
  explicit RosEnvironment(std::string node_name) : node_name_(std::move(node_name)), master_(node_name_) {}
  void SetUp() override {
    const std::string why = master_.Start();
    ASSERT_EQ(why, "") << why;
    int argc = 0;
    ros::init(argc, nullptr, node_name_, ros::init_options::NoSigintHandler);
    handle_ = new ros::NodeHandle();
    Current() = this;
  }
  void TearDown() override {
    delete handle_;
    handle_ = nullptr;
    ros::shutdown();
  }
  /// The process's node handle. @pre the environment is set up.
  static ros::NodeHandle& Handle() { return *Current()->handle_; }

 private:
  static RosEnvironment*& Current() {
    static RosEnvironment* current = nullptr;
    return current;
  }
  std::string node_name_;
  LoopbackMaster master_;
  ros::NodeHandle* handle_ = nullptr;
};

}  // namespace clothmpc::testing

#endif  // CLOTHMPC_TESTS_ROS_SUPPORT_ROS_ENVIRONMENT_H_
