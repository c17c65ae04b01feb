// The RViz markers on a master of the test's own (tests/ros_support): `clothmpc view RUN --ros`
// plays a run folder of known geometry, every row once, at real time; clothmpc_wam_sim_node
// draws its cloth, the reference and the TCP frame.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <thread>
#include <vector>

#include <ros/ros.h>
#include <visualization_msgs/MarkerArray.h>

#include "clothmpc/common/csv.h"
#include "clothmpc/ros_msgs/markers.h"
#include "clothmpc/runner/mesh_log.h"
#include "loopback_master.h"

namespace clothmpc::view {
namespace {

namespace fs = std::filesystem;
using Steady = std::chrono::steady_clock;

struct Received {
  std::mutex mutex;
  std::vector<visualization_msgs::MarkerArray> arrays;
  std::vector<Steady::time_point> at;
  void On(const visualization_msgs::MarkerArray::ConstPtr& m) {
    std::lock_guard<std::mutex> lock(mutex);
    arrays.push_back(*m);
    at.push_back(Steady::now());
  }
  size_t size() {
    std::lock_guard<std::mutex> lock(mutex);
    return arrays.size();
  }
};

const visualization_msgs::Marker* Find(const visualization_msgs::MarkerArray& a, const std::string& ns, int id = 0) {
  for (const auto& m : a.markers) {
    if (m.ns == ns && m.id == id) return &m;
  }
  return nullptr;
}

constexpr int kRows = 25;
constexpr double kTs = 0.02;

// Row i's lower corners, estimate and TCP: simple functions of i, so the test knows them.
double RefX(int i, int side) { return 0.1 * side + 0.001 * i; }

// A run folder of kRows rows with a 3 x 3 SOM and a 2 x 2 estimate logged at every row.
fs::path WriteRun(const fs::path& dir) {
  fs::create_directories(dir);
  std::ofstream log(dir / "log.csv");
  log << "t_s,ref_xL_m,ref_xR_m,ref_yL_m,ref_yR_m,ref_zL_m,ref_zR_m,est_xL_m,est_xR_m,est_yL_m,est_yR_m,est_zL_m,est_zR_m,"
         "tcp_act_x_m,tcp_act_y_m,tcp_act_z_m,tcp_act_qx,tcp_act_qy,tcp_act_qz,tcp_act_qw\n";
  runner::MeshLog meshes;
  meshes.ts_s = kTs;
  meshes.every_steps = 1;
  for (int i = 0; i < kRows; ++i) {
    const double t = (i + 1) * kTs;
    log << t << "," << RefX(i, 0) << "," << RefX(i, 1) << ",-0.5,-0.5,0.1,0.1,0,0,0,0,0,0,"
        << "0.05,-0.5," << 0.4 + 0.001 * i << ",0,0,0.7071067811865476,0.7071067811865476\n";  // 90° about z
    std::vector<double> som(27), est(12);
    for (int k = 0; k < 9; ++k) {
      som[k] = 0.1 * (k % 3) + 0.001 * i;
      som[9 + k] = -0.5;
      som[18 + k] = 0.1 * (k / 3);
    }
    for (int k = 0; k < 4; ++k) {
      est[k] = 0.2 * (k % 2);
      est[4 + k] = -0.49;
      est[8 + k] = 0.2 * (k / 2) + 0.001 * i;
    }
    meshes.som.Append(t, som.data(), {3, 3});
    meshes.estimate.Append(t, est.data(), {2, 2});
  }
  runner::WriteMeshLog(dir, meshes);
  std::ofstream(dir / "kpis.json") << "{}";
  std::ofstream(dir / "config.resolved.json") << "{}";
  return dir;
}

TEST(RvizMarkers, TheShippedRvizConfigShowsTheTopicFrameAndEveryNamespace) {
  std::ifstream in(std::string(CLOTHMPC_SOURCE_DIR) + "/configs/ros/clothmpc.rviz");
  ASSERT_TRUE(in.good());
  std::stringstream text;
  text << in.rdbuf();
  const std::string rviz = text.str();
  EXPECT_THAT(rviz, ::testing::HasSubstr(std::string("Marker Topic: ") + ros_msgs::kMarkersTopic + "\n"));
  EXPECT_THAT(rviz, ::testing::HasSubstr(std::string("Fixed Frame: ") + ros_msgs::kWorldFrame + "\n"));
  for (const char* ns : {ros_msgs::kClothNs, ros_msgs::kReferenceNs, ros_msgs::kEstimateNs, ros_msgs::kTcpNs}) {
    EXPECT_THAT(rviz, ::testing::HasSubstr(std::string("        ") + ns + ": true\n")) << ns;
  }
}

// One master and one roscpp for the whole program (roscpp starts once per process).
class RosEnvironment : public ::testing::Environment {
 public:
  void SetUp() override {
    const std::string why = master.Start();
    ASSERT_EQ(why, "") << why;
    int argc = 0;
    ros::init(argc, nullptr, "view_markers_test", ros::init_options::NoSigintHandler);
    nh = new ros::NodeHandle();
    spinner = new ros::AsyncSpinner(1);
    spinner->start();
  }
  void TearDown() override {
    spinner->stop();
    delete spinner;
    delete nh;
    ros::shutdown();
  }
  static testing::LoopbackMaster master;
  static ros::NodeHandle* nh;
  static ros::AsyncSpinner* spinner;
};
testing::LoopbackMaster RosEnvironment::master{"view_markers"};
ros::NodeHandle* RosEnvironment::nh = nullptr;
ros::AsyncSpinner* RosEnvironment::spinner = nullptr;
[[maybe_unused]] const auto* const kEnv = ::testing::AddGlobalTestEnvironment(new RosEnvironment);

TEST(RvizMarkers, ViewPlaysARunFolderAndTheSimulatorNodeDrawsItsCloth) {
  testing::LoopbackMaster& master = RosEnvironment::master;
  Received got;
  ros::Subscriber sub = RosEnvironment::nh->subscribe(ros_msgs::kMarkersTopic, 1000, &Received::On, &got);
  const fs::path run = WriteRun(master.dir() / "run");

  testing::ChildProcess view;
  view.Start({CLOTHMPC_BIN, "view", run.string(), "--ros"}, master.dir() / "view.log");
  ASSERT_TRUE(view.Wait(30)) << view.Log();
  ASSERT_EQ(view.exit_status(), 0) << view.Log();
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  {
    std::lock_guard<std::mutex> lock(got.mutex);
    // The player waits for this subscriber before its first row: no row is lost.
    ASSERT_EQ(got.arrays.size(), static_cast<size_t>(kRows)) << view.Log();
    // Real time: the last row goes out (kRows - 1) Ts after the first (a lower bound only:
    // a loaded machine may be later, never earlier).
    EXPECT_GE(std::chrono::duration<double>(got.at.back() - got.at.front()).count(), 0.9 * (kRows - 1) * kTs);
    for (int i : {0, 17}) {
      const visualization_msgs::MarkerArray& a = got.arrays[static_cast<size_t>(i)];
      const visualization_msgs::Marker* cloth = Find(a, ros_msgs::kClothNs);
      ASSERT_NE(cloth, nullptr);
      EXPECT_EQ(cloth->type, visualization_msgs::Marker::TRIANGLE_LIST);
      EXPECT_EQ(cloth->header.frame_id, ros_msgs::kWorldFrame);
      ASSERT_EQ(cloth->points.size(), 2u * 2 * 2 * 3);  // 4 cells, 2 triangles, 3 corners
      // The first triangle: nodes 0, 1, 4 of row i's frame (float32 in the log).
      EXPECT_NEAR(cloth->points[0].x, 0.001 * i, 1e-7);
      EXPECT_NEAR(cloth->points[1].x, 0.1 + 0.001 * i, 1e-7);
      EXPECT_NEAR(cloth->points[2].z, 0.1, 1e-7);
      const visualization_msgs::Marker* ref = Find(a, ros_msgs::kReferenceNs);
      ASSERT_NE(ref, nullptr);
      EXPECT_EQ(ref->type, visualization_msgs::Marker::POINTS);
      ASSERT_EQ(ref->points.size(), 2u);
      EXPECT_NEAR(ref->points[0].x, RefX(i, 0), 1e-12);
      EXPECT_NEAR(ref->points[1].x, RefX(i, 1), 1e-12);
      EXPECT_NEAR(ref->points[1].z, 0.1, 1e-12);
      const visualization_msgs::Marker* est = Find(a, ros_msgs::kEstimateNs);
      ASSERT_NE(est, nullptr);
      ASSERT_EQ(est->points.size(), 4u);  // every node of the logged estimate, not only the corners
      EXPECT_NEAR(est->points[3].z, 0.2 + 0.001 * i, 1e-7);
      // The TCP frame: 90° about z, so its x axis points along world y.
      const visualization_msgs::Marker* x_axis = Find(a, ros_msgs::kTcpNs, 0);
      ASSERT_NE(x_axis, nullptr);
      ASSERT_EQ(x_axis->points.size(), 2u);
      EXPECT_NEAR(x_axis->points[0].z, 0.4 + 0.001 * i, 1e-12);
      EXPECT_NEAR(x_axis->points[1].x - x_axis->points[0].x, 0, 1e-12);
      EXPECT_NEAR(x_axis->points[1].y - x_axis->points[0].y, 0.08, 1e-12);
    }
  }

  // The simulator node, on the wall clock with no controller: it holds the start pose.
  {
    std::lock_guard<std::mutex> lock(got.mutex);
    got.arrays.clear();
  }
  testing::ChildProcess node;
  node.Start({CLOTHMPC_SIM_NODE, std::string(CLOTHMPC_SOURCE_DIR) + "/configs/default.json", "--mode", "realtime"},
             master.dir() / "node.log");
  const Steady::time_point give_up = Steady::now() + std::chrono::seconds(30);
  while (got.size() < 5 && Steady::now() < give_up && node.Running()) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  node.Stop();
  std::lock_guard<std::mutex> lock(got.mutex);
  ASSERT_GE(got.arrays.size(), 5u) << node.Log();
  const visualization_msgs::MarkerArray& a = got.arrays.front();
  const visualization_msgs::Marker* cloth = Find(a, ros_msgs::kClothNs);
  const visualization_msgs::Marker* ref = Find(a, ros_msgs::kReferenceNs);
  ASSERT_NE(cloth, nullptr);
  ASSERT_NE(ref, nullptr);
  EXPECT_EQ(cloth->points.size(), 2u * 9 * 9 * 3);  // the FEM cloth n 10
  ASSERT_EQ(ref->points.size(), 2u);
  // The cloth starts with its lower corners on the reference's first row (docs/ros.md); in the
  // first steps it sags under gravity by millimetres, and the reference moves as slowly.
  const geometry_msgs::Point& lower_left = cloth->points[0];
  EXPECT_LT(std::hypot(lower_left.x - ref->points[0].x, lower_left.y - ref->points[0].y, lower_left.z - ref->points[0].z), 0.02);
  EXPECT_EQ(Find(a, ros_msgs::kTcpNs, 2) != nullptr, true);
}

// A closed-loop run with robot/wam_ros against the simulator node in lockstep (a linear plant
// and a 4.5 s trajectory, as integration_ros_test): the run publishes the observer's estimate,
// the reference and the TCP frame after each step. The last array is compared with what the run
// wrote: its estimate with mesh_log.json's last frame, the reference and the TCP with log.csv's
// last row.
TEST(RvizMarkers, ARunWithRobotWamRosPublishesItsEstimate) {
  testing::LoopbackMaster& master = RosEnvironment::master;
  const fs::path dir = master.dir() / "wam_ros_run";
  fs::create_directories(dir);
  std::ofstream(dir / "short.json") << R"({"format": "clothmpc-trajectory/1", "name": "short", "frame": "world",
    "start": {"left_m": [-0.15, -0.4, -0.05], "right_m": [0.15, -0.4, -0.05]},
    "segments": [{"hold": 25}, {"move_m": [0.0, -0.05, 0.05], "steps": 150}, {"hold": 50}]})";
  const std::vector<std::string> sets = {
      "--set", "/reference/trajectory=" + (dir / "short.json").string(), "--set",
      R"(/som={"plugin": "model/linear_com", "n_rows": 4, "stiffness_n_per_m": [-41.7998405537012, -39.1879707090799, -91.4967890838762], "damping_n_s_per_m": [-1.72864429464933, -1.33085664353071, -2.2554123678956], "delta_l0z_m": 0.0709542759848484})",
      "--set", R"(/vision/camera_pose={"position_m": [0.1, -1.4, 0.0], "rotation_rows": [[1, 0, 0], [0, 0, 1], [0, -1, 0]]})"};
  Received got;
  ros::Subscriber sub = RosEnvironment::nh->subscribe(ros_msgs::kMarkersTopic, 10000, &Received::On, &got);
  std::vector<std::string> node_args = {CLOTHMPC_SIM_NODE, std::string(CLOTHMPC_SOURCE_DIR) + "/configs/default.json", "--mode", "lockstep"};
  node_args.insert(node_args.end(), sets.begin(), sets.end());
  testing::ChildProcess node;
  node.Start(node_args, dir / "node.log");
  const Steady::time_point give_up = Steady::now() + std::chrono::seconds(30);
  while (node.Log().find("ready") == std::string::npos && node.Running() && Steady::now() < give_up) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_TRUE(node.Running()) << node.Log();
  std::vector<std::string> run_args = {CLOTHMPC_BIN, "run", std::string(CLOTHMPC_SOURCE_DIR) + "/configs/ros/wam_ros.json",
                                       "--out", (dir / "run").string(), "--quiet"};
  run_args.insert(run_args.end(), sets.begin(), sets.end());
  testing::ChildProcess run;
  run.Start(run_args, dir / "run.log");
  ASSERT_TRUE(run.Wait(120)) << run.Log();
  ASSERT_EQ(run.exit_status(), 0) << run.Log() << "\nnode:\n" << node.Log();
  node.Stop();
  std::this_thread::sleep_for(std::chrono::milliseconds(300));

  const runner::MeshLog meshes = runner::ReadMeshLog(dir / "run" / runner::kMeshLogFile);  // wam_ros.json extends default.json
  CsvOptions csv;
  csv.has_header = true;
  csv.allow_nan = true;
  const NumericTable log = ReadNumericCsv(dir / "run" / "log.csv", csv);
  auto column = [&](const std::string& name) {
    const auto it = std::find(log.header.begin(), log.header.end(), name);
    return static_cast<size_t>(it - log.header.begin());
  };
  std::lock_guard<std::mutex> lock(got.mutex);
  std::vector<const visualization_msgs::MarkerArray*> run_arrays;
  for (const auto& a : got.arrays) {
    if (Find(a, ros_msgs::kEstimateNs) != nullptr) run_arrays.push_back(&a);
  }
  // Arrays published before this subscriber's connection came up are not delivered (the run
  // does not wait for RViz): on a loaded machine the first hundred milliseconds may be many
  // steps of a lockstep run, so only half are asked for; the last one is what is compared.
  ASSERT_GE(run_arrays.size(), log.rows.size() / 2) << "of " << log.rows.size() << " steps";
  const visualization_msgs::MarkerArray& last = *run_arrays.back();
  const visualization_msgs::Marker* est = Find(last, ros_msgs::kEstimateNs);
  const int n = meshes.estimate.grid.num_nodes(), f = meshes.estimate.num_frames() - 1;
  ASSERT_EQ(est->points.size(), static_cast<size_t>(n));  // the B-SOM n 4: 16 nodes
  for (int k : {0, 5, n - 1}) {
    EXPECT_NEAR(est->points[static_cast<size_t>(k)].x, meshes.estimate.positions[(static_cast<size_t>(f) * n + k) * 3], 1e-6);
    EXPECT_NEAR(est->points[static_cast<size_t>(k)].z, meshes.estimate.positions[(static_cast<size_t>(f) * n + k) * 3 + 2], 1e-6);
  }
  const std::vector<double>& row = log.rows.back();
  const visualization_msgs::Marker* ref = Find(last, ros_msgs::kReferenceNs);
  ASSERT_EQ(ref->points.size(), 2u);
  EXPECT_DOUBLE_EQ(ref->points[1].y, row[column("ref_yR_m")]);
  EXPECT_DOUBLE_EQ(ref->points[0].z, row[column("ref_zL_m")]);
  const visualization_msgs::Marker* x_axis = Find(last, ros_msgs::kTcpNs, 0);
  ASSERT_NE(x_axis, nullptr);
  EXPECT_DOUBLE_EQ(x_axis->points[0].x, row[column("tcp_act_x_m")]);
  EXPECT_DOUBLE_EQ(x_axis->points[0].z, row[column("tcp_act_z_m")]);
}

}  // namespace
}  // namespace clothmpc::view
