// sensor/ros_mesh through its C vtable against a fake segmentation node in the test process, on
// the test's own master: stamps into run time with the epoch parameter, the values as published
// (float32, NaN kept), sizes checked, meshes from before the run dropped, the SOMstate variant.
#include <chrono>
#include <cmath>
#include <limits>
#include <string>
#include <thread>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <ros/ros.h>

#include "cloth_segmentation_msgs/ClothMesh.h"
#include "clothmpc/ros_msgs/node.h"
#include "clothmpc/ros_msgs/topics.h"
#include "clothmpc/sdk/abi.h"
#include "clothmpc/testing/plugin_library.h"
#include "ros_environment.h"
#include "mpc_vision/SOMstate.h"

namespace clothmpc::ros_mesh {
namespace {

using Steady = std::chrono::steady_clock;

[[maybe_unused]] const auto* const kEnv =
    ::testing::AddGlobalTestEnvironment(new testing::RosEnvironment("ros_mesh_test"));

class RosMesh : public ::clothmpc::testing::PluginVtableTest<clothmpc_sensor_vtable> {
 protected:
  void SetUp() override {
    OpenVtable(CLOTHMPC_ROS_MESH_PLUGIN_PATH);
    if (HasFatalFailure()) return;
    topic_ = "/m" + std::to_string(counter_++);
    pos_.resize(3 * 16);
    vel_.resize(3 * 16);
  }
  void TearDown() override {
    if (self_ != nullptr) vtable_->destroy(self_);
  }
  bool Create(const nlohmann::json& c) {
    self_ = PluginVtableTest::Create(c, nlohmann::json::object());
    return self_ != nullptr;
  }
  void Sense(double t) {
    clothmpc_cloth_view v{};
    v.struct_size = sizeof(v);
    v.t_s = t;
    ASSERT_EQ(vtable_->sense(self_, &v, nullptr, &error_), CLOTHMPC_OK) << error_text_;
  }
  // Polls until a measurement comes or `wait_s` pass.
  bool Poll(double t_now, clothmpc_measurement* m, double wait_s = 2.0) {
    const Steady::time_point t0 = Steady::now();
    while (std::chrono::duration<double>(Steady::now() - t0).count() < wait_s) {
      *m = {};
      m->struct_size = sizeof(*m);
      m->positions = pos_.data();
      m->velocities = vel_.data();
      m->capacity_nodes = 16;
      int32_t available = 0;
      EXPECT_EQ(vtable_->poll(self_, t_now, m, &available, &error_), CLOTHMPC_OK) << error_text_;
      if (available) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    return false;
  }
  template <class Pub>
  void WaitConnected(const Pub& p) {
    const Steady::time_point t0 = Steady::now();
    while (p.getNumSubscribers() == 0 && std::chrono::duration<double>(Steady::now() - t0).count() < 5.0) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }

  static int counter_;
  std::string topic_;
  clothmpc_instance* self_ = nullptr;
  std::vector<double> pos_, vel_;
};
int RosMesh::counter_ = 0;

cloth_segmentation_msgs::ClothMesh Mesh(const ros::Time& stamp, int n, float offset) {
  cloth_segmentation_msgs::ClothMesh m;
  m.header.stamp = stamp;
  m.size = n;
  for (int k = 0; k < n * n; ++k) {
    m.x.push_back(0.1f * k + offset);
    m.y.push_back(-0.01f * k);
    m.z.push_back(1.5f);
  }
  return m;
}

TEST_F(RosMesh, DeliversTheSegmentationMeshInRunTime) {
  ASSERT_TRUE(Create({{"topic", topic_}, {"n_rows", 4}})) << error_text_;
  const clothmpc_sensor_info info = GetInfo<clothmpc_sensor_info>(self_);
  EXPECT_EQ(info.n_rows, 4);
  EXPECT_EQ(info.n_cols, 4);
  EXPECT_EQ(info.frame, CLOTHMPC_FRAME_CAMERA_RAW);
  ros::Publisher pub = testing::RosEnvironment::Handle().advertise<cloth_segmentation_msgs::ClothMesh>(topic_, 10);
  WaitConnected(pub);
  // The run's t = 0, as robot/wam_ros publishes it.
  const ros::Time epoch(ros::Time::now().sec, 500);
  ros::param::set(ros_msgs::kRunEpochParam, ros_msgs::TimeText(epoch));
  Sense(0.02);
  pub.publish(Mesh(epoch - ros::Duration(0.5), 4, 9.f));  // before the run: dropped
  pub.publish(Mesh(epoch + ros::Duration(0.1), 3, 0.f));  // 3 x 3: dropped
  cloth_segmentation_msgs::ClothMesh good = Mesh(epoch + ros::Duration(0.1), 4, 0.f);
  good.z[5] = std::numeric_limits<float>::quiet_NaN();
  pub.publish(good);
  clothmpc_measurement m{};
  ASSERT_TRUE(Poll(0.2, &m));
  EXPECT_EQ(m.capture_time_s, 0.1);  // exact: stamps are mapped in integer nanoseconds
  EXPECT_LE(m.delivery_time_s, 0.2);
  EXPECT_EQ(m.frame, CLOTHMPC_FRAME_CAMERA_RAW);
  EXPECT_EQ(m.has_velocity, 0);
  EXPECT_EQ(m.n_rows, 4);
  EXPECT_EQ(pos_[3], static_cast<double>(0.1f * 3));
  EXPECT_EQ(pos_[16 + 3], static_cast<double>(-0.01f * 3));
  EXPECT_TRUE(std::isnan(pos_[32 + 5]));
  EXPECT_EQ(pos_[32 + 6], 1.5);
  EXPECT_FALSE(Poll(0.2, &m, 0.1)) << "only one mesh was valid";
  ros::param::del(ros_msgs::kRunEpochParam);
}

TEST_F(RosMesh, SomStateIsAWorldStateWithVelocities) {
  ASSERT_TRUE(Create({{"topic", topic_}, {"n_rows", 2}, {"message", "som_state"}})) << error_text_;
  const clothmpc_sensor_info info = GetInfo<clothmpc_sensor_info>(self_);
  EXPECT_EQ(info.frame, CLOTHMPC_FRAME_WORLD);
  ros::Publisher pub = testing::RosEnvironment::Handle().advertise<mpc_vision::SOMstate>(topic_, 10);
  WaitConnected(pub);
  // No epoch parameter: ROS time minus the host time of the first sense.
  Sense(1.0);
  const ros::Time t0 = ros::Time::now() - ros::Duration(1.0);
  mpc_vision::SOMstate s;
  s.header.stamp = ros::Time::now();
  s.size = 2;
  for (int i = 0; i < 24; ++i) s.states.push_back(0.5f * i);
  pub.publish(s);
  clothmpc_measurement m{};
  ASSERT_TRUE(Poll(1.5, &m));
  EXPECT_EQ(m.frame, CLOTHMPC_FRAME_WORLD);
  EXPECT_EQ(m.has_velocity, 1);
  EXPECT_NEAR(m.capture_time_s, (s.header.stamp - t0).toSec(), 0.05);
  EXPECT_EQ(pos_[11], 5.5);
  EXPECT_EQ(vel_[0], 6.0);
  EXPECT_EQ(vel_[11], 11.5);
}

}  // namespace
}  // namespace clothmpc::ros_mesh
