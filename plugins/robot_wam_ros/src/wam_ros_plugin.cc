// robot/wam_ros: the WAM (or anything that speaks the same topics) over ROS 1 through roscpp
// (docs/ros.md). Each control step it publishes the desired TCP pose
// (geometry_msgs/PoseStamped, optionally also the authors' Cartesian-controller goal), and it
// reports the measured TCP pose and joints it subscribes to. A watchdog refuses to command
// while those inputs are stale: it keeps publishing the last pose it commanded while they were
// fresh ("the last safe pose"), reports stale = 1 and counts each refused command in
// clipped_total, logs once per event, and stops the run when the inputs stay stale for
// abort_after_s.
//
// Time: the run's t = 0 is the ROS time of the last reset (the epoch); it is published as the
// parameter /clothmpc/run_epoch so that sensor/ros_mesh maps stamps with the same origin.
// "sync": "free" (a real robot: Advance waits until ROS time reaches the step's end and takes
// the newest state) or "lockstep" (a simulator on ROS sim time that steps once per command:
// Advance waits for the state stamped at the step's end; clothmpc_wam_sim_node --mode lockstep).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <geometry_msgs/PoseStamped.h>
#include <nlohmann/json.hpp>
#include <ros/callback_queue.h>
#include <ros/ros.h>
#include <sensor_msgs/JointState.h>

#include "cartesian_msgs/CartesianCommand.h"
#include "clothmpc/mesh/frames.h"
#include "clothmpc/ros_msgs/node.h"
#include "clothmpc/ros_msgs/topics.h"
#include "clothmpc/sdk/options.h"
#include "clothmpc/sdk/plugin.h"

namespace clothmpc::wam_ros {
namespace {

constexpr const char* kName = "robot/wam_ros";
using Steady = std::chrono::steady_clock;

// The options of the component entry (the defaults of the topics and parameters are the
// ros_msgs constants that the other ROS nodes use).
const sdk::OptionTable& Table() {
  static const sdk::OptionTable table =
      sdk::OptionTable(kName)
          .Closed()
          .String("node_name", "clothmpc",
                  "ROS node name (the first ROS plug-in of the process names the node)")
          .Boolean("anonymous", true,
                   "append a unique suffix to the node name (several runs on one master)")
          .Enum("sync", "free", {"free", "lockstep"},
                "free: a real robot, Advance waits until ROS time reaches the step's end and "
                "takes the newest state; lockstep: a simulator on ROS sim time that steps once "
                "per command (clothmpc_wam_sim_node --mode lockstep), Advance waits for the state "
                "stamped at the step's end")
          .Schema({{"type", nullptr}})
          .String("desired_topic", ros_msgs::kDesiredTcpTopic,
                  "geometry_msgs/PoseStamped published every step: the desired TCP pose (world)")
          .String("cartesian_goal_topic", "",
                  "also publish the pose as cartesian_msgs/CartesianCommand here (the authors' "
                  "WAM controller: /iri_wam_controller/CartesianControllerNewGoal); empty = off")
          .Number("cartesian_goal_duration_s", 0.01, "s",
                  "the goal's duration field (the authors: 0.01 s)")
          .Above(0)
          .String("actual_tcp_topic", ros_msgs::kActualTcpTopic,
                  "geometry_msgs/PoseStamped subscribed: the measured TCP pose (world)")
          .String("joint_states_topic", ros_msgs::kJointStatesTopic, "sensor_msgs/JointState subscribed")
          .Strings("joint_names", nlohmann::json::array(),
                   "the joints to report, in order, by name; empty = the first 7 of each message")
          .Items(-1, 7)
          .Boolean("require_joints", true,
                   "joint states count for the watchdog (false: only the TCP pose)")
          .String("frame_id", ros_msgs::kWorldFrame, "header.frame_id of the published poses")
          .Number("timeout_s", 0.2, "s",
                  "watchdog: an input not received for longer (wall clock) is stale; lockstep: "
                  "the longest wait for the step's state")
          .Above(0).Max(60)
          .Number("abort_after_s", 2.0, "s",
                  "stop the run (error) when the inputs stay stale this long (wall clock); 0 = "
                  "never")
          .Min(0)
          .Number("connect_timeout_s", 10.0, "s",
                  "how long reset waits for the first TCP pose (and joints, and in lockstep a "
                  "subscriber of the desired pose)")
          .Above(0).Max(600)
          .Number("max_start_error_m", 0.05, "m",
                  "reset fails when the measured TCP is farther than this from the initial "
                  "command (the arm would jump)")
          .Above(0)
          .Number("width_m", 0.0, "m",
                  "rigid piece (corner to corner) for the reported grasp; 0 = the cloth width "
                  "from the reference")
          .Min(0)
          .Number("tcp_offset_m", 0.09, "m", "Δh: TCP to corner line (eq. 2_localoffset)")
          .String("epoch_param", ros_msgs::kRunEpochParam,
                  "parameter that receives the ROS time of t = 0 at each reset (sensor/ros_mesh "
                  "reads it); empty = none");
  return table;
}
Eigen::Isometry3d PoseOf(const clothmpc_pose& p, const char* what) {
  const Eigen::Quaterniond q(p.q_xyzw[3], p.q_xyzw[0], p.q_xyzw[1], p.q_xyzw[2]);
  const double n = q.norm();
  if (!std::isfinite(n) || n < 1e-9 || !std::isfinite(p.p_W[0]) || !std::isfinite(p.p_W[1]) ||
      !std::isfinite(p.p_W[2])) {
    throw sdk::Error(std::string(what) + ": the TCP pose is not finite or its quaternion is zero");
  }
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = q.normalized().toRotationMatrix();
  X.translation() = Eigen::Vector3d(p.p_W[0], p.p_W[1], p.p_W[2]);
  return X;
}

std::string Fmt(const char* f, double a, double b = 0, double c = 0) {
  char buf[256];
  std::snprintf(buf, sizeof(buf), f, a, b, c);
  return buf;
}

class WamRosRobot final : public sdk::Robot {
 public:
  WamRosRobot(const nlohmann::json& config, const sdk::Context& context)
      : WamRosRobot(sdk::Entry(Table(), config), context, 0) {}

  WamRosRobot(const sdk::Entry& c, const sdk::Context& context, int /*filled*/)
      : lockstep_(c.String("sync") == "lockstep"),
        desired_topic_(c.String("desired_topic")),
        goal_topic_(c.String("cartesian_goal_topic")),
        goal_duration_s_(c.Number("cartesian_goal_duration_s")),
        tcp_topic_(c.String("actual_tcp_topic")),
        joints_topic_(c.String("joint_states_topic")),
        joint_names_(c.Strings("joint_names")),
        require_joints_(c.Boolean("require_joints")),
        frame_id_(c.String("frame_id")),
        timeout_s_(c.Number("timeout_s")),
        abort_after_s_(c.Number("abort_after_s")),
        connect_timeout_s_(c.Number("connect_timeout_s")),
        max_start_error_m_(c.Number("max_start_error_m")),
        width_m_(c.Number("width_m") > 0 ? c.Number("width_m") : context.cloth_width_m),
        tcp_offset_m_(c.Number("tcp_offset_m")),
        epoch_param_(c.String("epoch_param")) {
    for (const std::string* t : {&desired_topic_, &tcp_topic_, &joints_topic_}) {
      if (t->empty()) throw sdk::Error(std::string(kName) + ": topic names must not be empty");
    }
    nh_ = ros_msgs::NodeHandleOn(&queue_, c.String("node_name"), c.Boolean("anonymous"), kName);
    pub_desired_ = nh_->advertise<geometry_msgs::PoseStamped>(desired_topic_, 100);
    if (!goal_topic_.empty()) pub_goal_ = nh_->advertise<cartesian_msgs::CartesianCommand>(goal_topic_, 100);
    // No Nagle: in lockstep every step is a round trip through the simulator.
    sub_tcp_ = nh_->subscribe(tcp_topic_, 100, &WamRosRobot::OnTcp, this, ros::TransportHints().tcpNoDelay());
    sub_joints_ = nh_->subscribe(joints_topic_, 100, &WamRosRobot::OnJoints, this,
                                 ros::TransportHints().tcpNoDelay());
  }

  ~WamRosRobot() override {
    if (epoch_set_ && !epoch_param_.empty()) ros::param::del(epoch_param_);
    sub_tcp_.shutdown();
    sub_joints_.shutdown();
    pub_desired_.shutdown();
    pub_goal_.shutdown();
    // The last NodeHandle of the process shuts roscpp down (it started it).
    nh_.reset();
  }

  void Reset(const clothmpc_robot_command& initial) override {
    const Eigen::Isometry3d X0 = PoseOf(initial.X_WT, "reset");
    if (lockstep_ && !ros::Time::isSimTime()) {
      throw sdk::Error("sync = \"lockstep\" needs ROS sim time (/use_sim_time true before "
                       "the run starts; clothmpc_wam_sim_node --mode lockstep sets it): start the simulator first, "
                       "or use sync \"free\"");
    }
    // Wait for the robot: a TCP pose (and joints), and in lockstep a subscriber of our command
    // (the simulator steps once per command: a command nobody hears would stall it).
    const Steady::time_point give_up = Steady::now() + Dur(connect_timeout_s_);
    while (true) {
      queue_.callAvailable(ros::WallDuration(0.005));
      const bool have = have_tcp_ && (!require_joints_ || have_joints_) &&
                        (!lockstep_ || (pub_desired_.getNumSubscribers() > 0 && !ros::Time::now().isZero()));
      if (have) break;
      if (Steady::now() > give_up) {
        const std::string what =
            !have_tcp_ ? "no TCP pose (geometry_msgs/PoseStamped) on " + sub_tcp_.getTopic()
            : (require_joints_ && !have_joints_) ? "no joint states (sensor_msgs/JointState) on " + sub_joints_.getTopic()
            : pub_desired_.getNumSubscribers() == 0 ? "nobody subscribes to " + pub_desired_.getTopic()
                                                    : "no /clock message";
        throw sdk::Error(what + " within connect_timeout_s = " +
                         Fmt("%g", connect_timeout_s_) + " s; is the robot driver (or clothmpc_wam_sim_node) "
                         "running on this master?");
      }
    }
    epoch_ = lockstep_ ? tcp_stamp_ : ros::Time::now();
    epoch_set_ = true;
    if (!epoch_param_.empty()) ros::param::set(epoch_param_, ros_msgs::TimeText(epoch_));
    const double err = (tcp_.translation() - X0.translation()).norm();
    if (err > max_start_error_m_) {
      const Eigen::Vector3d a = tcp_.translation(), d = X0.translation();
      throw sdk::Error("the measured TCP (" + Fmt("%.4f, %.4f, %.4f", a[0], a[1], a[2]) +
                       ") m is " + Fmt("%.4f", err) + " m from the initial command (" +
                       Fmt("%.4f, %.4f, %.4f", d[0], d[1], d[2]) + ") m, more than max_start_error_m = " +
                       Fmt("%g", max_start_error_m_) + " m: move the arm to the start pose first");
    }
    desired_ = safe_ = initial.X_WT;
    target_s_ = 0;
    commanded_ = false;
    stale_ = false;
    if (!lockstep_) Publish(safe_, 0.0);  // hold at the start (lockstep: one message = one step)
  }

  void Command(const clothmpc_robot_command& command) override {
    RequireReset("command");
    PoseOf(command.X_WT, "command");
    queue_.callAvailable();
    UpdateStale(false);
    desired_ = command.X_WT;
    if (stale_) {
      ++refused_;
      Publish(safe_, command.t_s);
    } else {
      safe_ = desired_;
      Publish(safe_, command.t_s);
    }
    commanded_ = true;
  }

  void Advance(double dt_s) override {
    RequireReset("advance");
    if (!commanded_) Publish(safe_, target_s_);  // no command this step: hold
    commanded_ = false;
    target_s_ += dt_s;
    const ros::Time target = ros_msgs::AtRunTime(epoch_, target_s_);
    const ros::Time target_lo = ros_msgs::AtRunTime(epoch_, target_s_ - 1e-6);
    const Steady::time_point t0 = Steady::now();
    const Steady::time_point give_up = t0 + Dur(lockstep_ ? timeout_s_ : dt_s + timeout_s_);
    bool arrived = false;
    while (true) {
      queue_.callAvailable(ros::WallDuration(lockstep_ ? 0.0002 : 0.001));
      const bool time_ok = ros::Time::now() >= target;
      const bool state_ok = !lockstep_ || (tcp_stamp_ >= target_lo &&
                                           (!require_joints_ || joints_stamp_ >= target_lo));
      if (time_ok && state_ok) {
        arrived = true;
        break;
      }
      if (Steady::now() > give_up) break;
    }
    UpdateStale(lockstep_ && !arrived);
    if (stale_ && abort_after_s_ > 0 &&
        std::chrono::duration<double>(Steady::now() - stale_since_).count() > abort_after_s_) {
      throw sdk::Error("no fresh " + StaleWhat() + " for " +
                       Fmt("%.2f", std::chrono::duration<double>(Steady::now() - stale_since_).count()) +
                       " s (timeout_s " + Fmt("%g", timeout_s_) + ", abort_after_s " + Fmt("%g", abort_after_s_) +
                       "): the robot driver is gone; stopping the run (the last safe pose stays commanded)");
    }
  }

  clothmpc_robot_state State() const override {
    clothmpc_robot_state s{};
    s.struct_size = sizeof(s);
    const Eigen::Isometry3d& X = tcp_;
    const Eigen::Quaterniond q(X.linear());
    s.X_WT.struct_size = sizeof(s.X_WT);
    for (int i = 0; i < 3; ++i) s.X_WT.p_W[i] = X.translation()[i];
    s.X_WT.q_xyzw[0] = tcp_q_[0];
    s.X_WT.q_xyzw[1] = tcp_q_[1];
    s.X_WT.q_xyzw[2] = tcp_q_[2];
    s.X_WT.q_xyzw[3] = tcp_q_[3];
    const mesh::CornerPair c = mesh::CornersFromTcp(X, width_m_, tcp_offset_m_);
    s.grasp.struct_size = sizeof(s.grasp);
    for (int i = 0; i < 3; ++i) {
      s.grasp.left_W[i] = c.left_W[i];
      s.grasp.right_W[i] = c.right_W[i];
    }
    s.num_joints = static_cast<int32_t>(joints_.size());
    for (size_t j = 0; j < joints_.size() && j < 7; ++j) s.joints_rad[j] = joints_[j];
    s.stale = stale_ ? 1 : 0;
    s.clipped_total = refused_;
    s.t_s = epoch_set_ ? ros_msgs::SecondsSince(tcp_stamp_, epoch_) : 0.0;
    return s;
  }

 private:
  static Steady::duration Dur(double s) {
    return std::chrono::duration_cast<Steady::duration>(std::chrono::duration<double>(s));
  }

  void RequireReset(const char* what) const {
    if (!epoch_set_) throw sdk::Error(std::string(what) + " before reset");
  }

  void OnTcp(const geometry_msgs::PoseStamped::ConstPtr& m) {
    const auto& p = m->pose.position;
    const auto& o = m->pose.orientation;
    const Eigen::Quaterniond q(o.w, o.x, o.y, o.z);
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z) || !(q.norm() > 1e-9)) {
      if (!warned_bad_tcp_) ROS_WARN_STREAM(kName << ": ignoring a non-finite TCP pose on " << tcp_topic_);
      warned_bad_tcp_ = true;
      return;
    }
    tcp_ = Eigen::Isometry3d::Identity();
    tcp_.linear() = q.normalized().toRotationMatrix();
    tcp_.translation() = Eigen::Vector3d(p.x, p.y, p.z);
    tcp_q_[0] = o.x;
    tcp_q_[1] = o.y;
    tcp_q_[2] = o.z;
    tcp_q_[3] = o.w;
    tcp_stamp_ = m->header.stamp;
    tcp_received_ = Steady::now();
    have_tcp_ = true;
  }

  void OnJoints(const sensor_msgs::JointState::ConstPtr& m) {
    std::vector<double> q;
    if (joint_names_.empty()) {
      for (size_t j = 0; j < m->position.size() && j < 7; ++j) q.push_back(m->position[j]);
    } else {
      for (const std::string& name : joint_names_) {
        size_t j = 0;
        while (j < m->name.size() && m->name[j] != name) ++j;
        if (j >= m->name.size() || j >= m->position.size()) {
          if (!warned_bad_joints_) {
            ROS_WARN_STREAM(kName << ": joint \"" << name << "\" is not in the JointState on " << joints_topic_
                                  << "; ignoring these messages (joint_names)");
          }
          warned_bad_joints_ = true;
          return;
        }
        q.push_back(m->position[j]);
      }
    }
    joints_ = std::move(q);
    joints_stamp_ = m->header.stamp;
    joints_received_ = Steady::now();
    have_joints_ = true;
  }

  void Publish(const clothmpc_pose& pose, double t_s) {
    geometry_msgs::PoseStamped m;
    m.header.seq = seq_++;
    m.header.stamp = ros_msgs::AtRunTime(epoch_, t_s);
    m.header.frame_id = frame_id_;
    m.pose.position.x = pose.p_W[0];
    m.pose.position.y = pose.p_W[1];
    m.pose.position.z = pose.p_W[2];
    m.pose.orientation.x = pose.q_xyzw[0];
    m.pose.orientation.y = pose.q_xyzw[1];
    m.pose.orientation.z = pose.q_xyzw[2];
    m.pose.orientation.w = pose.q_xyzw[3];
    if (!goal_topic_.empty()) {
      cartesian_msgs::CartesianCommand g;
      g.desired_pose = m;
      g.duration = goal_duration_s_;
      pub_goal_.publish(g);
    }
    pub_desired_.publish(m);
  }

  std::string StaleWhat() const {
    const Steady::time_point now = Steady::now();
    const bool tcp_old = !have_tcp_ || now - tcp_received_ > Dur(timeout_s_);
    if (tcp_old || !require_joints_) return "TCP pose on " + tcp_topic_;
    const bool joints_old = !have_joints_ || now - joints_received_ > Dur(timeout_s_);
    return joints_old ? "joint states on " + joints_topic_ : "state for the step (lockstep) on " + tcp_topic_;
  }

  // Stale: an input not received within timeout_s, or (lockstep) the step's state missing.
  void UpdateStale(bool step_missing) {
    const Steady::time_point now = Steady::now();
    bool stale = step_missing || !have_tcp_ || now - tcp_received_ > Dur(timeout_s_);
    if (require_joints_) stale = stale || !have_joints_ || now - joints_received_ > Dur(timeout_s_);
    if (stale && !stale_) {
      stale_since_ = now;
      ROS_WARN_STREAM(kName << ": no fresh " << StaleWhat() << " within timeout_s = " << timeout_s_
                            << " s: holding the last safe pose and refusing commands");
    } else if (!stale && stale_) {
      const double d = std::chrono::duration<double>(now - stale_since_).count();
      ROS_WARN_STREAM(kName << ": inputs fresh again after " << d << " s; commanding again ("
                            << refused_ << " commands refused so far)");
    }
    stale_ = stale;
  }

  const bool lockstep_;
  const std::string desired_topic_, goal_topic_;
  const double goal_duration_s_;
  const std::string tcp_topic_, joints_topic_;
  const std::vector<std::string> joint_names_;
  const bool require_joints_;
  const std::string frame_id_;
  const double timeout_s_, abort_after_s_, connect_timeout_s_, max_start_error_m_;
  double width_m_;
  const double tcp_offset_m_;
  const std::string epoch_param_;

  ros::CallbackQueue queue_;
  std::unique_ptr<ros::NodeHandle> nh_;
  ros::Publisher pub_desired_, pub_goal_;
  ros::Subscriber sub_tcp_, sub_joints_;

  bool have_tcp_ = false, have_joints_ = false, warned_bad_tcp_ = false, warned_bad_joints_ = false;
  Eigen::Isometry3d tcp_ = Eigen::Isometry3d::Identity();
  double tcp_q_[4] = {0, 0, 0, 1};
  ros::Time tcp_stamp_, joints_stamp_;
  Steady::time_point tcp_received_, joints_received_;
  std::vector<double> joints_;

  ros::Time epoch_;
  bool epoch_set_ = false;
  clothmpc_pose desired_{}, safe_{};
  double target_s_ = 0;
  bool commanded_ = false;
  bool stale_ = false;
  Steady::time_point stale_since_;
  int32_t refused_ = 0;
  uint32_t seq_ = 0;
};

}  // namespace
}  // namespace clothmpc::wam_ros

CLOTHMPC_EXPORT_ROBOT(clothmpc::wam_ros::WamRosRobot, "robot/wam_ros", "0.1.0",
                      "the WAM over ROS 1 (roscpp): publishes the desired TCP pose every step, reports the "
                      "measured TCP pose and joints; a watchdog holds the last safe pose when they go stale",
                      ::clothmpc::wam_ros::Table().schema_text())
