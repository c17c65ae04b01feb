// clothmpc_wam_sim_node: the real setup's ROS side, simulated (docs/ros.md). It loads the plant of a clothmpc config through the project's loader (its /som, its
// /robot, e.g. robot/wam_sim, and its /sensor, e.g. sensor/rgbd_sim, created exactly as
// `clothmpc run` creates them: same schema, seeds and disturbances) and speaks what a WAM with
// its Cartesian controller and a Kinect with the segmentation node speak:
//   subscribes  /mpc_controller/u_TCP (geometry_msgs/PoseStamped), or with --command-type
//               cartesian /iri_wam_controller/CartesianControllerNewGoal (CartesianCommand)
//   publishes   /iri_wam_controller/libbarrett_link_tcp (PoseStamped, the actual TCP),
//               /joint_states (sensor_msgs/JointState), /cloth_segmentation/cloth_mesh
//               (cloth_segmentation_msgs/ClothMesh, camera frame, raw order, stamp = capture),
//               /clothmpc_sim/camera_pose_true (PoseStamped, latched: the true camera pose),
//               lockstep only: /clothmpc_sim/step (clothmpc_msgs/SimStep, latched: the barrier),
//               /clothmpc/markers (visualization_msgs/MarkerArray for RViz: the cloth, the
//               reference's lower corners, the TCP frame; docs/viewer.md "RViz")
// --mode realtime: steps every Ts on the wall clock with the newest command (a real robot).
// --mode lockstep: ROS sim time; sets /use_sim_time, publishes /clock, and steps exactly once
// per command received; with robot/wam_ros and sensor/ros_mesh "sync": "lockstep" a
// cross-process run then follows the same sequence of states as the in-process run of the
// same config. Nothing is lost or late: it takes its first step only once the mesh and step
// topics have a subscriber (a message published before a subscriber's connection is up is
// not delivered to it), and after each step it publishes a SimStep naming the last mesh
// published, which the client's sensor waits for (the topics are separate connections).
// The plant starts as the runner starts it: the cloth flat with its lower corners on the
// reference's first row, the arm at the TCP pose of its upper corners.
#include <signal.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <iostream>
#include <string>
#include <thread>
#include <vector>

#include <geometry_msgs/PoseStamped.h>
#include <ros/callback_queue.h>
#include <ros/ros.h>
#include <rosgraph_msgs/Clock.h>
#include <sensor_msgs/JointState.h>

#include "cartesian_msgs/CartesianCommand.h"
#include "cloth_segmentation_msgs/ClothMesh.h"
#include "clothmpc_msgs/SimStep.h"
#include "clothmpc/common/error.h"
#include "clothmpc/mesh/frames.h"
#include "clothmpc/mesh/mesh.h"
#include "clothmpc/ros_msgs/markers.h"
#include "clothmpc/ros_msgs/node.h"
#include "clothmpc/ros_msgs/topics.h"
#include "clothmpc/runner/closed_loop.h"
#include "clothmpc/runner/experiment.h"
#include "clothmpc/runner/plant.h"

namespace clothmpc::ros_sim {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using Steady = std::chrono::steady_clock;

const char* kUsage =
    "usage: clothmpc_wam_sim_node CONFIG [--set /json/pointer=value]... [--mode lockstep|realtime]\n"
    "         [--node-name NAME] [--command-type pose|cartesian] [--command-topic T] [--tcp-topic T]\n"
    "         [--joint-topic T] [--mesh-topic T] [--true-camera-pose-topic T] [--step-topic T]\n"
    "         [--markers-topic T] [--connect-timeout-s S] [--quiet]\n"
    "\n"
    "Simulates the real setup's ROS side from the /som, /robot and /sensor entries of a clothmpc\n"
    "config (e.g. configs/default.json: robot/wam_sim, sensor/rgbd_sim, model/fem_som), on the\n"
    "master of $ROS_MASTER_URI. Subscribes the desired TCP pose (default /mpc_controller/u_TCP,\n"
    "geometry_msgs/PoseStamped; --command-type cartesian: the authors' Cartesian-controller goal\n"
    "/iri_wam_controller/CartesianControllerNewGoal), publishes the actual TCP pose\n"
    "(/iri_wam_controller/libbarrett_link_tcp), the joints (/joint_states), the raw camera mesh\n"
    "(/cloth_segmentation/cloth_mesh), the true camera pose (/clothmpc_sim/camera_pose_true) and,\n"
    "for RViz, the cloth, the reference and the TCP frame (/clothmpc/markers, MarkerArray).\n"
    "  --mode realtime   step every Ts on the wall clock with the newest command (default)\n"
    "  --mode lockstep   ROS sim time: set /use_sim_time, publish /clock, step once per command\n"
    "                    (pair with robot/wam_ros and sensor/ros_mesh \"sync\": \"lockstep\"); the first\n"
    "                    step waits up to --connect-timeout-s (10 s) for subscribers of the mesh\n"
    "                    and step (/clothmpc_sim/step) topics\n"
    "Prints \"clothmpc_wam_sim_node: ready\" once it publishes; stops on SIGINT or SIGTERM.\n";

std::atomic<bool> g_stop{false};
void OnSignal(int) { g_stop = true; }

struct Options {
  fs::path config;
  std::vector<std::string> sets;
  bool lockstep = false;
  std::string node_name = "clothmpc_wam_sim";
  bool cartesian = false;
  std::string command_topic, tcp_topic = ros_msgs::kActualTcpTopic, joint_topic = ros_msgs::kJointStatesTopic,
              mesh_topic = ros_msgs::kClothMeshTopic, true_pose_topic = ros_msgs::kTrueCameraPoseTopic,
              step_topic = ros_msgs::kSimStepTopic, markers_topic = ros_msgs::kMarkersTopic;
  double connect_timeout_s = 10.0;
  bool quiet = false;
};

Options Parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string s = argv[i];
    auto value = [&]() {
      if (i + 1 >= argc) throw InputError(s + " needs a value; see --help");
      return std::string(argv[++i]);
    };
    if (s == "--help" || s == "-h") {
      std::cout << kUsage;
      std::exit(0);
    } else if (s == "--set") {
      o.sets.push_back(value());
    } else if (s == "--mode") {
      const std::string m = value();
      if (m != "lockstep" && m != "realtime") throw InputError("--mode " + m + ": expected lockstep or realtime");
      o.lockstep = m == "lockstep";
    } else if (s == "--node-name") {
      o.node_name = value();
    } else if (s == "--command-type") {
      const std::string t = value();
      if (t != "pose" && t != "cartesian") throw InputError("--command-type " + t + ": expected pose or cartesian");
      o.cartesian = t == "cartesian";
    } else if (s == "--command-topic") {
      o.command_topic = value();
    } else if (s == "--tcp-topic") {
      o.tcp_topic = value();
    } else if (s == "--joint-topic") {
      o.joint_topic = value();
    } else if (s == "--mesh-topic") {
      o.mesh_topic = value();
    } else if (s == "--true-camera-pose-topic") {
      o.true_pose_topic = value();
    } else if (s == "--step-topic") {
      o.step_topic = value();
    } else if (s == "--markers-topic") {
      o.markers_topic = value();
    } else if (s == "--connect-timeout-s") {
      const std::string v = value();
      char* end = nullptr;
      o.connect_timeout_s = std::strtod(v.c_str(), &end);
      if (end == v.c_str() || *end != '\0' || !(o.connect_timeout_s > 0) || o.connect_timeout_s > 600) {
        throw InputError("--connect-timeout-s " + v + ": expected seconds in (0, 600]");
      }
    } else if (s == "--quiet" || s == "-q") {
      o.quiet = true;
    } else if (!s.empty() && s[0] == '-') {
      throw InputError("unknown option " + s + "; see --help");
    } else if (o.config.empty()) {
      o.config = s;
    } else {
      throw InputError("clothmpc_wam_sim_node takes one CONFIG; see --help");
    }
  }
  if (o.config.empty()) throw InputError("no CONFIG; see --help");
  if (o.command_topic.empty()) o.command_topic = o.cartesian ? ros_msgs::kCartesianGoalTopic : ros_msgs::kDesiredTcpTopic;
  return o;
}

geometry_msgs::Pose PoseMsg(const clothmpc_pose& p) {
  geometry_msgs::Pose m;
  m.position.x = p.p_W[0];
  m.position.y = p.p_W[1];
  m.position.z = p.p_W[2];
  m.orientation.x = p.q_xyzw[0];
  m.orientation.y = p.q_xyzw[1];
  m.orientation.z = p.q_xyzw[2];
  m.orientation.w = p.q_xyzw[3];
  return m;
}

class SimNode {
 public:
  SimNode(const Options& o, runner::Experiment& ex) : o_(o), ex_(ex), plant_(ex) {
    ts_s_ = ex.ts_s;
    tcp_offset_m_ = ex.spec.controller.tcp_offset_m;
    som_grid_ = plant_.grid();
    // The runner's plant, as `clothmpc run` starts it: the cloth flat and vertical with its
    // lower corners on r_0, the arm at the TCP pose of its upper corners; the disturbances of
    // /disturbances (the wind) act on it as in the loop.
    const clothmpc_robot_command init = plant_.Reset(tcp_offset_m_);
    const int n = som_grid_.num_nodes();
    hold_ = init.X_WT;
    const clothmpc_sensor_info& si = ex.sensor->info();
    const int mn = si.n_rows > 0 ? si.n_rows * si.n_cols : n;
    mesh_frame_ = si.frame;
    meas_pos_.resize(3 * mn);
    meas_vel_.resize(3 * mn);
    // The true camera pose when the sensor entry names one (sensor/rgbd_sim).
    const json& s = ex.spec.components.sensor;  // the plug-in's entry, as the plug-in takes it
    if (s.contains("camera_position_m") && s.contains("camera_rotation_rows")) {
      Eigen::Matrix3d R;
      for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) R(i, j) = s["camera_rotation_rows"][i][j].get<double>();
      }
      Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
      X.linear() = R;
      X.translation() << s["camera_position_m"][0].get<double>(), s["camera_position_m"][1].get<double>(),
          s["camera_position_m"][2].get<double>();
      true_camera_ = runner::ToSdkPose(X);
      have_true_camera_ = true;
    }
  }

  int Run() {
    ros_msgs::InitOnce(o_.node_name, false, "clothmpc_wam_sim_node");
    // Sim time must be on the parameter server before any run's node starts (roscpp reads it
    // once, at start).
    ros::param::set("/use_sim_time", o_.lockstep);
    ros::NodeHandle nh;
    nh.setCallbackQueue(&queue_);
    epoch_ = o_.lockstep ? ros::Time(static_cast<uint32_t>(ros::WallTime::now().sec), 0) : ros::Time::now();
    if (o_.lockstep) {
      clock_pub_ = nh.advertise<rosgraph_msgs::Clock>("/clock", 10, true);
      step_pub_ = nh.advertise<clothmpc_msgs::SimStep>(o_.step_topic, 100, true);
    }
    tcp_pub_ = nh.advertise<geometry_msgs::PoseStamped>(o_.tcp_topic, 100, true);
    joint_pub_ = nh.advertise<sensor_msgs::JointState>(o_.joint_topic, 100, true);
    mesh_pub_ = nh.advertise<cloth_segmentation_msgs::ClothMesh>(o_.mesh_topic, 100);
    markers_pub_ = nh.advertise<visualization_msgs::MarkerArray>(o_.markers_topic, 10);
    if (have_true_camera_) {
      true_pub_ = nh.advertise<geometry_msgs::PoseStamped>(o_.true_pose_topic, 1, true);
      geometry_msgs::PoseStamped m;
      m.header.stamp = epoch_;
      m.header.frame_id = ros_msgs::kWorldFrame;
      m.pose = PoseMsg(true_camera_);
      true_pub_.publish(m);
    }
    const ros::TransportHints hints = ros::TransportHints().tcpNoDelay();
    ros::Subscriber sub = o_.cartesian
        ? nh.subscribe(o_.command_topic, 1000, &SimNode::OnGoal, this, hints)
        : nh.subscribe(o_.command_topic, 1000, &SimNode::OnPose, this, hints);
    PublishClock();
    PublishState();
    PublishStep();
    std::printf("clothmpc_wam_sim_node: ready (%s, Ts %g ms, %s %dx%d, robot %s, sensor %s; commands on %s)\n",
                o_.lockstep ? "lockstep, sim time" : "realtime", ts_s_ * 1e3, ex_.som->name().c_str(),
                som_grid_.n_rows, som_grid_.n_cols, ex_.robot->name().c_str(), ex_.sensor->name().c_str(),
                o_.command_topic.c_str());
    std::fflush(stdout);
    if (o_.lockstep) {
      while (!g_stop && ros::ok()) {
        queue_.callAvailable(ros::WallDuration(0.05));
        while (!commands_.empty() && !g_stop) {
          if (k_ == 0) WaitForMeshSubscribers();
          const clothmpc_pose c = commands_.front();
          commands_.pop_front();
          Step(c);
        }
      }
    } else {
      const Steady::time_point start = Steady::now();
      while (!g_stop && ros::ok()) {
        std::this_thread::sleep_until(start + std::chrono::duration_cast<Steady::duration>(
                                                  std::chrono::duration<double>((k_ + 1) * ts_s_)));
        queue_.callAvailable();
        if (!commands_.empty()) {
          hold_ = commands_.back();  // the newest command, as a Cartesian controller takes it
          commands_.clear();
        }
        Step(hold_);
      }
    }
    if (!o_.quiet) std::printf("clothmpc_wam_sim_node: stopped after %d steps\n", k_);
    ros::param::del("/use_sim_time");
    return 0;
  }

 private:
  void OnPose(const geometry_msgs::PoseStamped::ConstPtr& m) { Push(m->pose); }
  void OnGoal(const cartesian_msgs::CartesianCommand::ConstPtr& m) { Push(m->desired_pose.pose); }
  void Push(const geometry_msgs::Pose& p) {
    clothmpc_pose c{};
    c.struct_size = sizeof(c);
    c.p_W[0] = p.position.x;
    c.p_W[1] = p.position.y;
    c.p_W[2] = p.position.z;
    c.q_xyzw[0] = p.orientation.x;
    c.q_xyzw[1] = p.orientation.y;
    c.q_xyzw[2] = p.orientation.z;
    c.q_xyzw[3] = p.orientation.w;
    commands_.push_back(c);
  }

  ros::Time At(double t_s) const { return ros_msgs::AtRunTime(epoch_, t_s); }

  // Lockstep: a mesh published before the client's subscription is connected on this side is
  // not delivered to it (and the client would wait for it in vain), so the first step waits
  // for subscribers of the mesh and step topics. A client without sensor/ros_mesh has none:
  // it steps after the timeout.
  void WaitForMeshSubscribers() {
    const Steady::time_point give_up = Steady::now() + std::chrono::duration_cast<Steady::duration>(
                                                             std::chrono::duration<double>(o_.connect_timeout_s));
    while (!g_stop && (mesh_pub_.getNumSubscribers() == 0 || step_pub_.getNumSubscribers() == 0)) {
      if (Steady::now() > give_up) {
        std::fprintf(stderr,
                     "clothmpc_wam_sim_node: no subscriber of %s and %s after %g s (--connect-timeout-s); "
                     "stepping without (meshes published now reach nobody)\n",
                     o_.mesh_topic.c_str(), o_.step_topic.c_str(), o_.connect_timeout_s);
        return;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  }

  // One control step of the runner's plant (robot, disturbances, SOM, sensor) with the newest
  // command.
  void Step(const clothmpc_pose& command) {
    const double t_k = k_ * ts_s_, t_next = (k_ + 1) * ts_s_;
    // Meshes that the camera delivers by the end of this step and that were captured before it
    // go out first, before the state of the step: a lockstep client then has them when it
    // has the state (they are on another connection).
    PublishMeshes(t_next);
    state_ = plant_.Step(runner::CommandFromTcp(command, t_k, ex_.cloth_width_m, tcp_offset_m_), k_);
    PublishMeshes(t_next);  // a camera without latency
    ++k_;
    PublishClock();
    PublishState();
    PublishStep();
  }

  void PublishMeshes(double t_now) {
    while (true) {
      clothmpc_measurement m{};
      m.struct_size = sizeof(m);
      m.positions = meas_pos_.data();
      m.velocities = meas_vel_.data();
      m.capacity_nodes = static_cast<uint32_t>(meas_pos_.size() / 3);
      if (!plant_.Poll(t_now, m)) return;
      cloth_segmentation_msgs::ClothMesh msg;
      msg.header.seq = mesh_seq_++;
      msg.header.stamp = At(m.capture_time_s);
      msg.header.frame_id = m.frame == CLOTHMPC_FRAME_WORLD ? ros_msgs::kWorldFrame : ros_msgs::kCameraFrame;
      const int n = m.n_rows * m.n_cols;
      msg.x.assign(m.positions, m.positions + n);
      msg.y.assign(m.positions + n, m.positions + 2 * n);
      msg.z.assign(m.positions + 2 * n, m.positions + 3 * n);
      msg.size = m.n_rows;
      mesh_pub_.publish(msg);
      last_mesh_capture_ = msg.header.stamp;
    }
  }

  void PublishClock() {
    if (!o_.lockstep) return;
    rosgraph_msgs::Clock c;
    c.clock = At(k_ * ts_s_);
    clock_pub_.publish(c);
  }

  // Lockstep: after the state of a step, the barrier that names the last mesh published.
  void PublishStep() {
    if (!o_.lockstep) return;
    clothmpc_msgs::SimStep m;
    m.header.stamp = At(k_ * ts_s_);
    m.header.frame_id = ros_msgs::kWorldFrame;
    m.step = static_cast<uint32_t>(k_);
    m.meshes_published = mesh_seq_;
    m.last_mesh_capture = last_mesh_capture_;
    step_pub_.publish(m);
  }

  void PublishState() {
    if (k_ == 0) state_ = ex_.robot->State();
    const ros::Time stamp = At(k_ * ts_s_);
    geometry_msgs::PoseStamped p;
    p.header.seq = static_cast<uint32_t>(k_);
    p.header.stamp = stamp;
    p.header.frame_id = ros_msgs::kWorldFrame;
    p.pose = PoseMsg(state_.X_WT);
    tcp_pub_.publish(p);
    sensor_msgs::JointState j;
    j.header.seq = static_cast<uint32_t>(k_);
    j.header.stamp = stamp;
    for (int i = 0; i < state_.num_joints && i < 7; ++i) {
      j.name.push_back(ros_msgs::kWamJointNames[i]);
      j.position.push_back(state_.joints_rad[i]);
    }
    joint_pub_.publish(j);
    PublishMarkers(stamp);
  }

  // For RViz: the cloth (the SOM: the real cloth's stand-in), the reference's lower corners at
  // this step and the TCP frame (docs/viewer.md "RViz").
  void PublishMarkers(const ros::Time& stamp) {
    if (markers_pub_.getNumSubscribers() == 0) return;
    visualization_msgs::MarkerArray a;
    const Eigen::VectorXd& x = plant_.cloth();
    a.markers.push_back(ros_msgs::ClothMarker(x.data(), som_grid_.n_rows, som_grid_.n_cols, stamp));
    const reference::Row& r = ex_.trajectory.rows[std::min(k_, ex_.trajectory.size() - 1)];
    a.markers.push_back(ros_msgs::PointsMarker(ros_msgs::kReferenceNs, {r[0], r[2], r[4], r[1], r[3], r[5]}, 0.015, stamp, 0, 0, 0));
    for (const visualization_msgs::Marker& m : ros_msgs::TcpFrameMarkers(state_.X_WT.p_W, state_.X_WT.q_xyzw, 0.08, stamp)) {
      a.markers.push_back(m);
    }
    markers_pub_.publish(a);
  }

  const Options& o_;
  runner::Experiment& ex_;
  runner::Plant plant_;
  double ts_s_ = 0.02, tcp_offset_m_ = 0.09;
  mesh::Grid som_grid_;
  int mesh_frame_ = CLOTHMPC_FRAME_CAMERA_RAW;
  std::vector<double> meas_pos_, meas_vel_;
  clothmpc_pose hold_{}, true_camera_{};
  bool have_true_camera_ = false;
  clothmpc_robot_state state_{};
  ros::CallbackQueue queue_;
  ros::Publisher clock_pub_, tcp_pub_, joint_pub_, mesh_pub_, true_pub_, step_pub_, markers_pub_;
  std::deque<clothmpc_pose> commands_;
  ros::Time epoch_;
  int k_ = 0;
  uint32_t mesh_seq_ = 0;
  ros::Time last_mesh_capture_;  // zero until the first mesh
};

int Main(int argc, char** argv) {
  const Options o = Parse(argc, argv);
  runner::ValidatedConfig cfg = runner::LoadAndValidate(o.config, o.sets);
  std::unique_ptr<runner::Experiment> ex = runner::Build(std::move(cfg));
  struct sigaction sa {};
  sa.sa_handler = &OnSignal;
  ::sigaction(SIGINT, &sa, nullptr);
  ::sigaction(SIGTERM, &sa, nullptr);
  SimNode node(o, *ex);
  return node.Run();
}

}  // namespace
}  // namespace clothmpc::ros_sim

int main(int argc, char** argv) {
  try {
    return clothmpc::ros_sim::Main(argc, argv);
  } catch (const clothmpc::InputError& e) {
    std::cerr << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "clothmpc_wam_sim_node: " << e.what() << "\n";
    return 1;
  }
}
