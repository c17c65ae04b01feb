// The loop closed across processes over ROS 1 (docs/ros.md): a master on
// loopback (its own port, ROS_HOME in a temporary folder; tests/ros_support), the simulator node
// clothmpc_wam_sim_node on configs/default.json (robot/wam_sim, sensor/rgbd_sim, the FEM cloth)
// and `clothmpc run configs/ros/wam_ros.json` (robot/wam_ros, sensor/ros_mesh), each a child
// process stopped by its PID when the test ends, also on a failed assertion. The KPIs are set
// against the in-process run of the same config.
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_runner.h"
#include "clothmpc/ros_msgs/topics.h"
#include "clothmpc/rosbag_io/bag.h"
#include "loopback_master.h"

namespace clothmpc::testing {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;
using nlohmann::json;

const std::string kSource = CLOTHMPC_SOURCE_DIR;
// The true camera pose of configs/default.json's sensor/rgbd_sim: the runs compared with the
// in-process one skip the calibration, whose 2 s the simulator's cloth would spend settling
// while the in-process calibration looks at the cloth frozen at its start.
const std::string kTruePose =
    "--set '/vision/camera_pose={\"position_m\": [0.1, -1.4, 0.0], \"rotation_rows\": [[1, 0, 0], [0, 0, 1], [0, -1, 0]]}'";

// A short trajectory (4.5 s: hold 0.5 s, 5 cm back and up over 3 s, hold 1 s) for the runs on
// the wall clock.
fs::path ShortTrajectory(const fs::path& dir) {
  const fs::path f = dir / "short.json";
  WriteFile(f, R"({"format": "clothmpc-trajectory/1", "name": "short", "frame": "world",
    "start": {"left_m": [-0.15, -0.4, -0.05], "right_m": [0.15, -0.4, -0.05]},
    "segments": [{"hold": 25}, {"move_m": [0.0, -0.05, 0.05], "steps": 150}, {"hold": 50}]})");
  return f;
}

class RosLoop : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = FreshDir(::testing::UnitTest::GetInstance()->current_test_info()->name());
    const std::string why = master_.Start();
    ASSERT_EQ(why, "") << why;
  }

  // Starts the simulator on `config` and waits until it publishes.
  void StartNode(const std::string& mode, const std::vector<std::string>& sets) {
    std::vector<std::string> args = {CLOTHMPC_SIM_NODE_BIN, kSource + "/configs/default.json", "--mode", mode};
    for (const std::string& s : sets) {
      args.push_back("--set");
      args.push_back(s);
    }
    node_.Start(args, dir_ / "node.log");
    const auto t0 = std::chrono::steady_clock::now();
    while (node_.Log().find("clothmpc_wam_sim_node: ready") == std::string::npos) {
      ASSERT_TRUE(node_.Running()) << "the simulator node exited: " << node_.Log();
      ASSERT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 30.0)
          << "the simulator node did not come up: " << node_.Log();
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }

  CliResult Run(const std::string& args) { return RunCli(args, master_.EnvWords()); }

  fs::path dir_;
  LoopbackMaster master_{::testing::UnitTest::GetInstance()->current_test_info()->name()};
  ChildProcess node_;  // declared after the master: stopped before it
};

// The linear COM as the plant in the default scheme (WAM sim, RGB-D camera, B-SOM), for the
// lockstep comparison with a tight bound (below).
const std::string kLinearSom =
    "/som={\"plugin\": \"model/linear_com\", \"n_rows\": 4, \"stiffness_n_per_m\": [-41.7998405537012, "
    "-39.1879707090799, -91.4967890838762], \"damping_n_s_per_m\": [-1.72864429464933, -1.33085664353071, "
    "-2.2554123678956], \"delta_l0z_m\": 0.0709542759848484}";

void ExpectSameFeedback(const json& a, const json& b) {
  for (const char* k : {"steps", "feedback_accepted", "feedback_far", "feedback_late", "feedback_invalid",
                        "vision_unusable", "robot_clipped", "fallback_steps"}) {
    EXPECT_EQ(b[k], a[k]) << k;
  }
  EXPECT_EQ(b["robot_stale_steps"], 0);
}

// Lockstep on ROS sim time: the simulator steps once per command, the run's robot waits for
// each step's state and its sensor for the step's barrier and meshes (clothmpc_msgs/SimStep),
// so the cross-process run goes through the same steps as the in-process one;
// what differs is that the meshes cross as float32 (ClothMesh) and the TCP as a quaternion.
// With a linear plant that changes KPI1 by 2.6e-11 m (measured): the bound checks that no
// message is lost, late or out of order.
TEST_F(RosLoop, LockstepAcrossProcessesMatchesTheInProcessRunOnALinearPlant) {
  const std::string sets = kTruePose + " --set '" + kLinearSom + "'";
  const CliResult in = RunCli("run configs/default.json " + sets + " --out " + (dir_ / "inproc").string() + " --quiet");
  ASSERT_EQ(in.exit_code, 0) << in.err;
  StartNode("lockstep", {kLinearSom});
  const CliResult ros = Run("run configs/ros/wam_ros.json " + sets + " --out " + (dir_ / "ros").string() + " --quiet");
  ASSERT_EQ(ros.exit_code, 0) << ros.err << "\nnode:\n" << node_.Log();
  const json a = ReadJson(dir_ / "inproc" / "kpis.json"), b = ReadJson(dir_ / "ros" / "kpis.json");
  EXPECT_EQ(b["plugins"]["robot"], "robot/wam_ros");
  EXPECT_EQ(b["plugins"]["sensor"], "sensor/ros_mesh");
  EXPECT_NEAR(b["kpi1_m"].get<double>(), a["kpi1_m"].get<double>(), 1e-9)
      << "in-process " << a["kpi1_m"] << " m, over ROS " << b["kpi1_m"] << " m";
  ExpectSameFeedback(a, b);
  // sensor/ros_mesh's lockstep barrier never had to give up on a step's meshes.
  EXPECT_THAT(ros.err, Not(HasSubstr("no longer in lockstep"))) << ros.err;
}

// With the wind of /disturbances: the simulator node steps the runner's own plant (robot,
// disturbances, SOM, sensor), so the wind acts on its cloth as in the loop and the two runs
// agree as closely as without it (the node used to refuse a wind it could not apply).
TEST_F(RosLoop, LockstepAcrossProcessesMatchesTheInProcessRunWithWind) {
  const std::string wind =
      "/disturbances/wind={\"velocity_m_per_s\": [0.0, 3.0, 0.0], \"t_start_s\": 2.0, \"t_end_s\": 6.0}";
  const std::string sets = kTruePose + " --set '" + kLinearSom + "' --set '" + wind + "'";
  const CliResult in = RunCli("run configs/default.json " + sets + " --out " + (dir_ / "inproc").string() + " --quiet");
  ASSERT_EQ(in.exit_code, 0) << in.err;
  const CliResult calm = RunCli("run configs/default.json " + kTruePose + " --set '" + kLinearSom + "' --out " +
                                (dir_ / "calm").string() + " --quiet");
  ASSERT_EQ(calm.exit_code, 0) << calm.err;
  StartNode("lockstep", {kLinearSom, wind});
  const CliResult ros = Run("run configs/ros/wam_ros.json " + sets + " --out " + (dir_ / "ros").string() + " --quiet");
  ASSERT_EQ(ros.exit_code, 0) << ros.err << "\nnode:\n" << node_.Log();
  const json a = ReadJson(dir_ / "inproc" / "kpis.json"), b = ReadJson(dir_ / "ros" / "kpis.json"),
             c = ReadJson(dir_ / "calm" / "kpis.json");
  // The wind moves KPI1 by a tenth of a millimetre or more; across processes the two runs agree
  // to micrometres. Not to rounding as without the wind: the meshes cross the process as
  // float32 (1e-7 m), and with the wind's velocity-dependent drag the camera's pixel grid turned
  // that into another depth pixel at one frame (1.2 mm at t = 17.9 s; the counts of
  // ExpectSameFeedback still agree). A node without the wind is 100 times farther off.
  EXPECT_GT(std::abs(a["kpi1_m"].get<double>() - c["kpi1_m"].get<double>()), 1e-4);
  EXPECT_NEAR(b["kpi1_m"].get<double>(), a["kpi1_m"].get<double>(), 1e-6 + 0.01 * std::abs(a["kpi1_m"].get<double>() - c["kpi1_m"].get<double>()))
      << "in-process " << a["kpi1_m"] << " m, over ROS " << b["kpi1_m"] << " m";
  ExpectSameFeedback(a, b);
}

// The same with the default plant, the inextensible FEM cloth: its projection (Newton to a
// 0.1 % constraint tolerance) turns any perturbation into mm within a second, so here the
// bound is the scheme's own sensitivity. Measured: in process, moving the camera pose by 1 nm
// (six ways) moves KPI1 from 27.37 mm to 27.41-27.95 mm; over ROS it is 27.69 mm (and the same
// to the bit on every lockstep run).
TEST_F(RosLoop, LockstepAcrossProcessesMatchesTheInProcessRunOnTheFemCloth) {
  const CliResult in = RunCli("run configs/default.json " + kTruePose + " --out " + (dir_ / "inproc").string() + " --quiet");
  ASSERT_EQ(in.exit_code, 0) << in.err;
  StartNode("lockstep", {});
  const CliResult ros = Run("run configs/ros/wam_ros.json " + kTruePose + " --out " + (dir_ / "ros").string() + " --quiet");
  ASSERT_EQ(ros.exit_code, 0) << ros.err << "\nnode:\n" << node_.Log();
  const json a = ReadJson(dir_ / "inproc" / "kpis.json"), b = ReadJson(dir_ / "ros" / "kpis.json");
  EXPECT_NEAR(b["kpi1_m"].get<double>(), a["kpi1_m"].get<double>(), 1e-3)
      << "in-process " << a["kpi1_m"] << " m, over ROS " << b["kpi1_m"] << " m";
  EXPECT_EQ(b["steps"], a["steps"]);
  EXPECT_NEAR(b["feedback_accepted"].get<int>(), a["feedback_accepted"].get<int>(), 5);
  EXPECT_EQ(b["robot_stale_steps"], 0);
}

// The real-time setting: the simulator steps every Ts of wall clock with the newest command (as
// a Cartesian controller does), the run is on the wall clock with its optimiser thread.
TEST_F(RosLoop, RealtimeAcrossProcessesTracksLikeTheInProcessRun) {
  const fs::path traj = ShortTrajectory(dir_);
  const std::string sets = kTruePose + " --set /reference/trajectory=" + traj.string();
  const CliResult in = RunCli("run configs/default.json " + sets + " --out " + (dir_ / "inproc").string() + " --quiet");
  ASSERT_EQ(in.exit_code, 0) << in.err;
  StartNode("realtime", {"/reference/trajectory=" + traj.string()});
  const CliResult ros = Run("run configs/ros/wam_ros.json " + sets +
                            " --set /robot/sync=free --set /sensor/sync=free --set /robot/timeout_s=0.2 --set /clock=wall --out " + (dir_ / "ros").string() + " --quiet");
  ASSERT_EQ(ros.exit_code, 0) << ros.err << "\nnode:\n" << node_.Log();
  const json a = ReadJson(dir_ / "inproc" / "kpis.json"), b = ReadJson(dir_ / "ros" / "kpis.json");
  // Measured over 3 runs (machine load 4): KPI1 in process 8.87 mm, over ROS 9.43-9.79 mm: a
  // command reaches the simulated arm at its next tick, up to one Ts later than in process.
  EXPECT_NEAR(b["kpi1_m"].get<double>(), a["kpi1_m"].get<double>(), 3e-3)
      << "in-process " << a["kpi1_m"] << " m, over ROS " << b["kpi1_m"] << " m";
  EXPECT_GT(b["feedback_accepted"].get<int>(), 0.8 * a["feedback_accepted"].get<int>());
  EXPECT_EQ(b["robot_stale_steps"], 0);
}

// The authors' calibration over ROS: the run calibrates from the simulator's meshes and TCP.
TEST_F(RosLoop, CalibratesTheCameraOverRos) {
  const fs::path traj = ShortTrajectory(dir_);
  StartNode("lockstep", {"/reference/trajectory=" + traj.string()});
  const CliResult ros = Run("run configs/ros/wam_ros.json --set /reference/trajectory=" + traj.string() + " --out " +
                            (dir_ / "ros").string() + " --quiet");
  ASSERT_EQ(ros.exit_code, 0) << ros.err << "\nnode:\n" << node_.Log();
  const json k = ReadJson(dir_ / "ros" / "kpis.json");
  ASSERT_TRUE(k.contains("vision")) << k.dump();
  EXPECT_GE(k["vision"]["calibration"]["accepted"].get<int>(), 18) << k["vision"].dump();  // of 20
  const json& T = k["vision"]["T_WC"];
  // In process the calibration finds the camera within 1.2 mm (docs/ros.md): it looks at the cloth
  // frozen flat at its start. Here the cloth is the simulator's, released at the start and
  // sagging while the camera looks (the authors' real setting): measured 4.1 mm (19 samples
  // accepted, lockstep, so every run gives the same).
  const double d = std::hypot(T[0][3].get<double>() - 0.1, T[1][3].get<double>() + 1.4, T[2][3].get<double>());
  EXPECT_LT(d, 6e-3) << k["vision"].dump();
  EXPECT_LT(k["kpi1_m"].get<double>(), 0.02);
}

// The watchdog end to end: the simulator dies mid-run, the run holds the last safe pose and
// stops after abort_after_s with the reason, exit status 1.
TEST_F(RosLoop, RunStopsWhenTheRobotGoesAway) {
  StartNode("realtime", {});
  ChildProcess run;
  run.Start({CLOTHMPC_BIN, "run", kSource + "/configs/ros/wam_ros.json", "--set", "/robot/sync=free", "--set", "/sensor/sync=free", "--set",
             "/robot/timeout_s=0.2", "--set", "/robot/abort_after_s=1.0", "--set",
             "/vision/camera_pose={\"position_m\": [0.1, -1.4, 0.0], \"rotation_rows\": [[1, 0, 0], [0, 0, 1], [0, -1, 0]]}",
             "--out", (dir_ / "ros").string(),
             "--quiet"},
            dir_ / "run.log");
  std::this_thread::sleep_for(std::chrono::milliseconds(2500));
  ASSERT_TRUE(run.Running()) << run.Log();
  node_.Stop();
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_TRUE(run.Wait(20.0)) << "the run did not stop without its robot: " << run.Log();
  const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(run.exit_status(), 1) << run.Log();
  EXPECT_LT(waited, 5.0);
  EXPECT_THAT(run.Log(), HasSubstr("holding the last safe pose"));
  EXPECT_THAT(run.Log(), HasSubstr("the robot driver is gone; stopping the run"));
  EXPECT_FALSE(fs::exists(dir_ / "ros" / "kpis.json"));
}

// Stop safely over ROS (docs/reliability.md, "Stop safely"): SIGINT to a run on the wall clock
// with robot/wam_ros and the simulator node. The run stops at its next step, publishes its hold
// (the actual TCP pose as the last desired pose: in the bag), keeps its record and exits 130.
TEST_F(RosLoop, ASignalStopsTheRunTheRobotHoldsAndTheRecordIsKept) {
  StartNode("realtime", {});
  ChildProcess run;
  run.Start({CLOTHMPC_BIN, "run", kSource + "/configs/ros/wam_ros.json", "--set", "/robot/sync=free", "--set",
             "/sensor/sync=free", "--set", "/robot/timeout_s=0.2", "--set", "/clock=wall", "--set", "/output/rosbag=true",
             "--set", "/vision/camera_pose={\"position_m\": [0.1, -1.4, 0.0], \"rotation_rows\": [[1, 0, 0], [0, 0, 1], [0, -1, 0]]}",
             "--out", (dir_ / "ros").string()},
            dir_ / "run.log");
  // The header comes once the handlers are installed; the run then takes 25 s of wall clock.
  while (run.Log().find("clothmpc run ") == std::string::npos) {
    ASSERT_TRUE(run.Running()) << run.Log();
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // some steps over ROS first
  ASSERT_TRUE(run.Running()) << run.Log();
  ASSERT_EQ(::kill(run.pid(), SIGINT), 0);
  ASSERT_TRUE(run.Wait(20.0)) << "the run did not stop on SIGINT: " << run.Log();
  EXPECT_EQ(run.exit_status(), 130) << run.Log();
  EXPECT_THAT(run.Log(), HasSubstr("clothmpc run: stopped by SIGINT after "));
  const json k = ReadJson(dir_ / "ros" / "kpis.json");
  EXPECT_EQ(k["interrupted"], true);
  EXPECT_EQ(k["plugins"]["robot"], "robot/wam_ros");
  EXPECT_LT(k["steps"].get<int>(), k["steps_planned"].get<int>());
  ASSERT_TRUE(fs::exists(dir_ / "ros" / "run.bag"));
  // What the run published last: the hold, at the last measured TCP position.
  const rosbag_io::BagReader bag(dir_ / "ros" / "run.bag");
  const std::vector<rosbag_io::BagMessage> desired = bag.Read(ros_msgs::kDesiredTcpTopic);
  const std::vector<rosbag_io::BagMessage> actual = bag.Read(ros_msgs::kActualTcpTopic);
  ASSERT_EQ(desired.size(), static_cast<size_t>(k["steps"].get<int>()) + 1);
  ASSERT_FALSE(actual.empty());
  for (const char* a : {"x", "y", "z"}) {
    EXPECT_DOUBLE_EQ(desired.back().value["pose"]["position"][a].get<double>(),
                     actual.back().value["pose"]["position"][a].get<double>()) << a;
  }
}

}  // namespace
}  // namespace clothmpc::testing
