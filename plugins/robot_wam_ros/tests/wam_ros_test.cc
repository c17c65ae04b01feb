// robot/wam_ros through its C vtable (dlopen, as the host loads it) against a fake WAM driver in
// the test process, on the test's own master (tests/ros_support/loopback_master.h): the
// topics, the state it reports, and the watchdog (stale inputs: hold the last safe pose,
// report, refuse, stop the run after abort_after_s).
#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <Eigen/Geometry>
#include <geometry_msgs/PoseStamped.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <ros/callback_queue.h>
#include <ros/ros.h>
#include <sensor_msgs/JointState.h>

#include "cartesian_msgs/CartesianCommand.h"
#include "clothmpc/ros_msgs/node.h"
#include "clothmpc/ros_msgs/topics.h"
#include "clothmpc/sdk/abi.h"
#include "clothmpc/testing/plugin_library.h"
#include "ros_environment.h"

namespace clothmpc::wam_ros {
namespace {

using ::testing::HasSubstr;
using Steady = std::chrono::steady_clock;

[[maybe_unused]] const auto* const kEnv =
    ::testing::AddGlobalTestEnvironment(new testing::RosEnvironment("wam_ros_test"));

// A WAM driver: publishes the measured TCP (`pose`) and joints every 5 ms while `alive`, and
// records the desired poses and Cartesian goals it receives.
class FakeDriver {
 public:
  explicit FakeDriver(const std::string& prefix) {
    ros::NodeHandle& nh = testing::RosEnvironment::Handle();
    tcp_ = nh.advertise<geometry_msgs::PoseStamped>(prefix + "/tcp", 10);
    joints_ = nh.advertise<sensor_msgs::JointState>(prefix + "/joints", 10);
    ros::NodeHandle own;
    own.setCallbackQueue(&queue_);
    desired_ = own.subscribe(prefix + "/desired", 1000, &FakeDriver::OnDesired, this);
    goal_ = own.subscribe(prefix + "/goal", 1000, &FakeDriver::OnGoal, this);
    spinner_ = std::make_unique<ros::AsyncSpinner>(1, &queue_);
    spinner_->start();
    thread_ = std::thread([this] {
      while (!quit_) {
        if (alive_) Publish();
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
    });
  }
  ~FakeDriver() {
    quit_ = true;
    thread_.join();
    spinner_->stop();
    desired_.shutdown();  // before queue_ goes
    goal_.shutdown();
  }

  void Publish() {
    geometry_msgs::PoseStamped p;
    p.header.stamp = ros::Time::now();
    {
      std::lock_guard<std::mutex> l(mu_);
      p.pose = pose_;
    }
    tcp_.publish(p);
    sensor_msgs::JointState j;
    j.header.stamp = p.header.stamp;
    j.name = {"j1", "j2", "j3", "j4", "j5", "j6", "j7", "extra"};
    j.position = {0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 9.0};
    joints_.publish(j);
  }
  void SetPose(const geometry_msgs::Pose& p) {
    std::lock_guard<std::mutex> l(mu_);
    pose_ = p;
  }
  void SetAlive(bool a) { alive_ = a; }
  bool WaitConnected(double s) {
    const auto t0 = Steady::now();
    while (tcp_.getNumSubscribers() == 0 || joints_.getNumSubscribers() == 0 || desired_.getNumPublishers() == 0) {
      if (std::chrono::duration<double>(Steady::now() - t0).count() > s) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return true;
  }
  std::vector<geometry_msgs::PoseStamped> Desired() {
    std::lock_guard<std::mutex> l(mu_);
    return desired_msgs_;
  }
  std::vector<cartesian_msgs::CartesianCommand> Goals() {
    std::lock_guard<std::mutex> l(mu_);
    return goal_msgs_;
  }
  // Waits until at least n desired poses arrived.
  std::vector<geometry_msgs::PoseStamped> WaitDesired(size_t n) {
    const auto t0 = Steady::now();
    while (Desired().size() < n && std::chrono::duration<double>(Steady::now() - t0).count() < 2.0) {
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    return Desired();
  }

 private:
  void OnDesired(const geometry_msgs::PoseStamped::ConstPtr& m) {
    std::lock_guard<std::mutex> l(mu_);
    desired_msgs_.push_back(*m);
  }
  void OnGoal(const cartesian_msgs::CartesianCommand::ConstPtr& m) {
    std::lock_guard<std::mutex> l(mu_);
    goal_msgs_.push_back(*m);
  }

  ros::Publisher tcp_, joints_;
  ros::Subscriber desired_, goal_;
  ros::CallbackQueue queue_;
  std::unique_ptr<ros::AsyncSpinner> spinner_;
  std::thread thread_;
  std::atomic<bool> quit_{false}, alive_{true};
  std::mutex mu_;
  geometry_msgs::Pose pose_;
  std::vector<geometry_msgs::PoseStamped> desired_msgs_;
  std::vector<cartesian_msgs::CartesianCommand> goal_msgs_;
};

geometry_msgs::Pose StartPose(double dx = 0) {
  // The TCP of the default scheme's start: (0, -0.4, 0.34), R = [Y_L X_L -Z_L] of a level cloth.
  geometry_msgs::Pose p;
  p.position.x = dx;
  p.position.y = -0.4;
  p.position.z = 0.34;
  p.orientation.x = std::sqrt(0.5);
  p.orientation.y = std::sqrt(0.5);
  p.orientation.z = 0;
  p.orientation.w = 0;
  return p;
}

clothmpc_robot_command Command(const geometry_msgs::Pose& p, double t) {
  clothmpc_robot_command c{};
  c.struct_size = sizeof(c);
  c.X_WT.struct_size = sizeof(c.X_WT);
  c.X_WT.p_W[0] = p.position.x;
  c.X_WT.p_W[1] = p.position.y;
  c.X_WT.p_W[2] = p.position.z;
  c.X_WT.q_xyzw[0] = p.orientation.x;
  c.X_WT.q_xyzw[1] = p.orientation.y;
  c.X_WT.q_xyzw[2] = p.orientation.z;
  c.X_WT.q_xyzw[3] = p.orientation.w;
  c.grasp.struct_size = sizeof(c.grasp);
  c.t_s = t;
  return c;
}

class WamRos : public ::clothmpc::testing::PluginVtableTest<clothmpc_robot_vtable> {
 protected:
  void SetUp() override {
    OpenVtable(CLOTHMPC_WAM_ROS_PLUGIN_PATH);
    if (HasFatalFailure()) return;
    EXPECT_STREQ(descriptor_->name, "robot/wam_ros");
    prefix_ = "/t" + std::to_string(counter_++);
  }
  void TearDown() override {
    if (self_ != nullptr) vtable_->destroy(self_);
  }

  nlohmann::json Config(nlohmann::json extra = {}) const {
    nlohmann::json c = {{"desired_topic", prefix_ + "/desired"}, {"actual_tcp_topic", prefix_ + "/tcp"},
                        {"joint_states_topic", prefix_ + "/joints"}, {"timeout_s", 0.1},
                        {"abort_after_s", 0.6}, {"connect_timeout_s", 2.0}};
    for (auto it = extra.begin(); it != extra.end(); ++it) c[it.key()] = it.value();
    return c;
  }
  bool Create(const nlohmann::json& config) {
    self_ = PluginVtableTest::Create(config, {{"ts_s", 0.02}, {"cloth_width_m", 0.3}, {"role", "robot"}});
    return self_ != nullptr;
  }
  clothmpc_robot_state State() {
    clothmpc_robot_state s{};
    s.struct_size = sizeof(s);
    EXPECT_EQ(vtable_->get_state(self_, &s, &error_), CLOTHMPC_OK) << error_text_;
    return s;
  }
  clothmpc_status Advance(double dt = 0.02) { return vtable_->advance(self_, dt, &error_); }

  static int counter_;
  std::string prefix_;
  clothmpc_instance* self_ = nullptr;
};
int WamRos::counter_ = 0;

TEST_F(WamRos, PublishesTheCommandAndReportsTheMeasuredState) {
  FakeDriver driver(prefix_);
  driver.SetPose(StartPose());
  ASSERT_TRUE(Create(Config({{"cartesian_goal_topic", prefix_ + "/goal"}, {"joint_names", {"j7", "j1"}}})))
      << error_text_;
  ASSERT_TRUE(driver.WaitConnected(5.0));
  const clothmpc_robot_command start = Command(StartPose(), 0.0);
  ASSERT_EQ(vtable_->reset(self_, &start, &error_), CLOTHMPC_OK) << error_text_;
  geometry_msgs::Pose a = StartPose(0.01);
  const clothmpc_robot_command ca = Command(a, 0.02);
  ASSERT_EQ(vtable_->command(self_, &ca, &error_), CLOTHMPC_OK) << error_text_;
  ASSERT_EQ(Advance(), CLOTHMPC_OK) << error_text_;
  // Free mode: Advance returns once ROS time has reached the step's end, epoch + 20 ms (on ROS
  // time, not a wall-clock duration of the call, which a loaded machine stretches or, from
  // a late reset, shortens).
  {
    std::string text;
    ros::Time epoch;
    ASSERT_TRUE(ros::param::get(ros_msgs::kRunEpochParam, text) && ros_msgs::ParseTimeText(text, &epoch));
    EXPECT_GE((ros::Time::now() - epoch).toSec(), 0.02 - 1e-9);
  }
  const auto got = driver.WaitDesired(2);  // the hold at reset, then the command
  ASSERT_GE(got.size(), 2u);
  EXPECT_EQ(got[1].pose.position.x, 0.01);
  EXPECT_EQ(got[1].header.frame_id, "iri_wam_link_base");
  EXPECT_NEAR((got[1].header.stamp - got[0].header.stamp).toSec(), 0.02, 1e-9);  // stamped with the step's time
  const auto goals = driver.Goals();
  ASSERT_GE(goals.size(), 2u);
  EXPECT_EQ(goals[1].desired_pose.pose.position.x, 0.01);
  EXPECT_EQ(goals[1].desired_pose.header.stamp, got[1].header.stamp);
  EXPECT_EQ(goals[1].duration, 0.01);
  const clothmpc_robot_state s = State();
  EXPECT_EQ(s.stale, 0);
  EXPECT_EQ(s.clipped_total, 0);
  EXPECT_EQ(s.X_WT.p_W[1], -0.4);
  ASSERT_EQ(s.num_joints, 2);  // by name, in the configured order
  EXPECT_EQ(s.joints_rad[0], 0.7);
  EXPECT_EQ(s.joints_rad[1], 0.1);
  // The grasp is the rigid piece of the measured TCP: corners 0.15 m either side, 9 cm below.
  EXPECT_NEAR(s.grasp.left_W[0], -0.15, 1e-12);
  EXPECT_NEAR(s.grasp.right_W[0], 0.15, 1e-12);
  EXPECT_NEAR(s.grasp.left_W[2], 0.25, 1e-12);
  // The epoch is published for sensor/ros_mesh.
  std::string epoch;
  ASSERT_TRUE(ros::param::get(ros_msgs::kRunEpochParam, epoch));
  ros::Time e;
  EXPECT_TRUE(ros_msgs::ParseTimeText(epoch, &e));
  EXPECT_EQ(e, got[0].header.stamp);
}

TEST_F(WamRos, WatchdogHoldsTheLastSafePoseWhileInputsAreStale) {
  FakeDriver driver(prefix_);
  driver.SetPose(StartPose());
  ASSERT_TRUE(Create(Config({{"abort_after_s", 0.0}}))) << error_text_;
  ASSERT_TRUE(driver.WaitConnected(5.0));
  const clothmpc_robot_command start = Command(StartPose(), 0.0);
  ASSERT_EQ(vtable_->reset(self_, &start, &error_), CLOTHMPC_OK) << error_text_;
  const clothmpc_robot_command ca = Command(StartPose(0.01), 0.02);
  ASSERT_EQ(vtable_->command(self_, &ca, &error_), CLOTHMPC_OK) << error_text_;
  ASSERT_EQ(Advance(), CLOTHMPC_OK) << error_text_;
  EXPECT_EQ(State().stale, 0);
  // The driver goes quiet: after timeout_s (0.1 s) the inputs are stale.
  driver.SetAlive(false);
  for (int i = 0; i < 8; ++i) ASSERT_EQ(Advance(), CLOTHMPC_OK) << error_text_;
  EXPECT_EQ(State().stale, 1);
  const size_t before = driver.Desired().size();
  const clothmpc_robot_command cb = Command(StartPose(0.05), 0.2);
  ASSERT_EQ(vtable_->command(self_, &cb, &error_), CLOTHMPC_OK) << error_text_;
  auto got = driver.WaitDesired(before + 1);
  ASSERT_GT(got.size(), before);
  EXPECT_EQ(got[before].pose.position.x, 0.01) << "a stale robot must keep the last safe pose, not take 0.05";
  EXPECT_EQ(State().clipped_total, 1);  // the refused command is counted
  // Every step in between held the same pose.
  for (size_t i = 2; i < got.size(); ++i) EXPECT_EQ(got[i].pose.position.x, 0.01) << i;
  // The driver is back: fresh again, commands go through.
  driver.SetAlive(true);
  for (int i = 0; i < 3; ++i) ASSERT_EQ(Advance(), CLOTHMPC_OK) << error_text_;
  EXPECT_EQ(State().stale, 0);
  const clothmpc_robot_command cc = Command(StartPose(0.02), 0.3);
  ASSERT_EQ(vtable_->command(self_, &cc, &error_), CLOTHMPC_OK) << error_text_;
  const Steady::time_point t0 = Steady::now();
  while (driver.Desired().back().pose.position.x != 0.02 &&
         std::chrono::duration<double>(Steady::now() - t0).count() < 2.0) {
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  EXPECT_EQ(driver.Desired().back().pose.position.x, 0.02);
  EXPECT_EQ(State().clipped_total, 1);
}

TEST_F(WamRos, StopsTheRunWhenTheDriverStaysGone) {
  FakeDriver driver(prefix_);
  driver.SetPose(StartPose());
  ASSERT_TRUE(Create(Config())) << error_text_;
  ASSERT_TRUE(driver.WaitConnected(5.0));
  const clothmpc_robot_command start = Command(StartPose(), 0.0);
  ASSERT_EQ(vtable_->reset(self_, &start, &error_), CLOTHMPC_OK) << error_text_;
  driver.SetAlive(false);
  const Steady::time_point t0 = Steady::now();
  clothmpc_status st = CLOTHMPC_OK;
  for (int i = 0; i < 200 && st == CLOTHMPC_OK; ++i) st = Advance();
  ASSERT_EQ(st, CLOTHMPC_ERROR);
  const double waited = std::chrono::duration<double>(Steady::now() - t0).count();
  EXPECT_GT(waited, 0.6);  // timeout_s + abort_after_s
  EXPECT_LT(waited, 1.5);
  EXPECT_THAT(error_text_, HasSubstr("no fresh TCP pose on " + prefix_ + "/tcp for"));
  EXPECT_THAT(error_text_, HasSubstr("the robot driver is gone; stopping the run"));
}

TEST_F(WamRos, ResetFailsWithoutDriverOrFarFromTheStart) {
  ASSERT_TRUE(Create(Config({{"connect_timeout_s", 0.3}}))) << error_text_;
  const clothmpc_robot_command start = Command(StartPose(), 0.0);
  ASSERT_EQ(vtable_->reset(self_, &start, &error_), CLOTHMPC_ERROR);
  EXPECT_THAT(error_text_, HasSubstr("no TCP pose (geometry_msgs/PoseStamped) on " + prefix_ +
                                  "/tcp within connect_timeout_s = 0.3 s"));
  FakeDriver driver(prefix_);
  driver.SetPose(StartPose(0.2));
  ASSERT_TRUE(driver.WaitConnected(5.0));
  ASSERT_EQ(vtable_->reset(self_, &start, &error_), CLOTHMPC_ERROR);
  EXPECT_THAT(error_text_, HasSubstr("is 0.2000 m from the initial command"));
  EXPECT_THAT(error_text_, HasSubstr("move the arm to the start pose first"));
}

TEST_F(WamRos, LockstepNeedsSimTime) {
  FakeDriver driver(prefix_);
  ASSERT_TRUE(Create(Config({{"sync", "lockstep"}}))) << error_text_;
  const clothmpc_robot_command start = Command(StartPose(), 0.0);
  ASSERT_EQ(vtable_->reset(self_, &start, &error_), CLOTHMPC_ERROR);
  EXPECT_THAT(error_text_, HasSubstr("sync = \"lockstep\" needs ROS sim time"));
}

}  // namespace
}  // namespace clothmpc::wam_ros
