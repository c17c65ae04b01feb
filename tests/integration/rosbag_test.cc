// ROS 1 bags end to end (docs/ros.md): a run records run.bag with the
// authors' topics (/output/rosbag), `clothmpc import --rosbag` reads it back into the canonical
// recording, which matches the run's log within float32 precision; and a bag built here from
// the data pack's closed-loop CSVs (data README §4: the authors' topic names and types) imports
// into what those CSVs hold. No master is needed to read or write bags.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_runner.h"
#include "clothmpc/mesh/mesh.h"
#include "clothmpc/recording/recording.h"
#include "clothmpc/rosbag_io/bag.h"
#include "clothmpc/vision/vision.h"

namespace clothmpc::testing {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

// A CSV as text fields by column name (int64 ns stamps do not survive a double).
struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  size_t Col(const std::string& name) const {
    for (size_t i = 0; i < header.size(); ++i) {
      if (header[i] == name) return i;
    }
    ADD_FAILURE() << "no column " << name;
    return 0;
  }
  double D(size_t row, const std::string& name) const { return std::strtod(rows[row][Col(name)].c_str(), nullptr); }
  int64_t I(size_t row, const std::string& name) const { return std::strtoll(rows[row][Col(name)].c_str(), nullptr, 10); }
};

Csv ReadCsv(const fs::path& p) {
  Csv c;
  std::ifstream in(p);
  std::string line;
  auto split = [](const std::string& l) {
    std::vector<std::string> f;
    std::stringstream s(l);
    for (std::string x; std::getline(s, x, ',');) f.push_back(x);
    return f;
  };
  if (std::getline(in, line)) c.header = split(line);
  while (std::getline(in, line)) {
    if (!line.empty()) c.rows.push_back(split(line));
  }
  return c;
}

const char* kCorner[6] = {"xL", "xR", "yL", "yR", "zL", "zR"};

// A run of the default scheme (FEM cloth, WAM sim, RGB-D camera with the calibration, B-SOM) on a
// 3 s trajectory, recorded as a bag, imported back.
TEST(RosBag, RunBagImportsBackIntoTheRunsLog) {
  const fs::path dir = FreshDir("rosbag_roundtrip");
  WriteFile(dir / "short.json", R"({"format": "clothmpc-trajectory/1", "name": "short", "frame": "world",
    "start": {"left_m": [-0.15, -0.4, -0.05], "right_m": [0.15, -0.4, -0.05]},
    "segments": [{"hold": 25}, {"move_m": [0.05, -0.05, 0.05], "steps": 100}, {"hold": 25}]})");
  const CliResult run = RunCli("run configs/default.json --set /reference/trajectory=" + (dir / "short.json").string() +
                               " --set /output/rosbag=true --out " + (dir / "run").string());
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_THAT(run.out, HasSubstr("run.bag}"));
  ASSERT_TRUE(fs::exists(dir / "run" / "run.bag"));
  EXPECT_FALSE(fs::exists(dir / "run" / "run.bag.partial"));

  // The authors' topics and types.
  {
    const rosbag_io::BagReader bag(dir / "run" / "run.bag");
    std::map<std::string, std::string> types;
    for (const auto& t : bag.topics()) types[t.name] = t.type;
    EXPECT_EQ(types["/mpc_controller/u_TCP"], "geometry_msgs/PoseStamped");
    EXPECT_EQ(types["/iri_wam_controller/CartesianControllerNewGoal"], "cartesian_msgs/CartesianCommand");
    EXPECT_EQ(types["/iri_wam_controller/libbarrett_link_tcp"], "geometry_msgs/PoseStamped");
    EXPECT_EQ(types["/joint_states"], "sensor_msgs/JointState");
    EXPECT_EQ(types["/cloth_segmentation/cloth_mesh"], "cloth_segmentation_msgs/ClothMesh");
    EXPECT_EQ(types["/mpc_controller/state_SOM"], "mpc_vision/SOMstate");
    EXPECT_EQ(types["/mpc_controller/camera_pose"], "geometry_msgs/Pose");
  }

  const CliResult imp = RunCli("import --rosbag " + (dir / "run" / "run.bag").string() + " --out " + (dir / "rec").string());
  ASSERT_EQ(imp.exit_code, 0) << imp.err;
  const recording::Recording rec = recording::Read(dir / "rec");
  const Csv log = ReadCsv(dir / "run" / "log.csv");
  const size_t steps = log.rows.size();
  ASSERT_EQ(steps, 150u);
  EXPECT_EQ(rec.grid.n_rows, 10);

  // tcp.csv: the measured TCP of every step, float64 exactly.
  ASSERT_TRUE(rec.tcp.has_value());
  ASSERT_EQ(rec.tcp->t_s.size(), steps);
  for (size_t k = 0; k < steps; ++k) {
    EXPECT_NEAR(rec.tcp->t_s[k], log.D(k, "t_s"), 1e-9) << k;
    const char* c[7] = {"x_m", "y_m", "z_m", "qx", "qy", "qz", "qw"};
    for (int i = 0; i < 7; ++i) EXPECT_EQ(rec.tcp->values(k, i), log.D(k, std::string("tcp_act_") + c[i])) << k;
  }
  // grasp.csv: the commanded corners, recovered from u_TCP through the rigid piece (the run's
  // command keeps the 0.30 m link to 1e-12 m).
  ASSERT_TRUE(rec.grasp.has_value());
  ASSERT_EQ(rec.grasp->t_s.size(), steps);
  for (size_t k = 0; k < steps; ++k) {
    EXPECT_NEAR(rec.grasp->t_s[k], log.D(k, "step") * 0.02, 1e-9);
    const int col[6] = {0, 3, 1, 4, 2, 5};  // xL xR yL yR zL zR -> xL yL zL xR yR zR
    for (int i = 0; i < 6; ++i) {
      EXPECT_NEAR(rec.grasp->values(k, col[i]), log.D(k, std::string("cmd_") + kCorner[i] + "_m"), 1e-9) << k;
    }
  }
  // mesh.csv: every vision sample the observer got (state_SOM, float32), at its capture time;
  // its lower corners are the log's vis_* on the step it arrived.
  const int n = rec.grid.num_nodes();
  size_t matched = 0;
  double last_capture = -1, worst = 0;
  for (size_t k = 0; k < steps; ++k) {
    const double tc = log.D(k, "vis_capture_s");
    if (std::isnan(tc) || tc == last_capture) continue;
    last_capture = tc;
    size_t f = 0;
    while (f < rec.t_s.size() && std::abs(rec.t_s[f] - tc) > 1e-9) ++f;
    ASSERT_LT(f, rec.t_s.size()) << "no frame at capture time " << tc;
    const int nodes[2] = {0, rec.grid.n_cols - 1};
    for (int a = 0; a < 3; ++a) {
      for (int side = 0; side < 2; ++side) {
        const double got = rec.positions(a * n + nodes[side], static_cast<Eigen::Index>(f));
        const double want = log.D(k, std::string("vis_") + kCorner[2 * a + side] + "_m");
        worst = std::max(worst, std::abs(got - want));
      }
    }
    ++matched;
  }
  EXPECT_EQ(matched, rec.t_s.size());
  EXPECT_GT(matched, 15u);
  // float32: half an ulp below 1 m is 6e-8 m.
  EXPECT_LT(worst, 6e-8);
  // joints.csv: 7 joints every step.
  const Csv joints = ReadCsv(dir / "rec" / "joints.csv");
  EXPECT_EQ(joints.rows.size(), steps);
  EXPECT_EQ(joints.header.size(), 8u);

  // The raw camera mesh through the authors' recipe with the bag's camera pose gives the same
  // world mesh (float32 camera coordinates instead of float32 world coordinates; the simulated
  // camera leaves no NaN here, where the recipe's fill and the vision chain's differ).
  const CliResult raw = RunCli("import --rosbag " + (dir / "run" / "run.bag").string() +
                               " --mesh-source cloth_mesh --out " + (dir / "rec_raw").string());
  ASSERT_EQ(raw.exit_code, 0) << raw.err;
  const recording::Recording rr = recording::Read(dir / "rec_raw");
  ASSERT_EQ(rr.t_s.size(), rec.t_s.size());
  EXPECT_LT((rr.positions - rec.positions).cwiseAbs().maxCoeff(), 5e-7);
}

TEST(RosBag, ImportErrorsNameTheBagAndWhatIsMissing) {
  const fs::path dir = FreshDir("rosbag_errors");
  WriteFile(dir / "not.bag", "not a bag\n");
  CliResult r = RunCli("import --rosbag " + (dir / "not.bag").string() + " --out " + (dir / "x").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr((dir / "not.bag").string() + ": not a readable ROS 1 bag"));
  {
    rosbag_io::RunBagWriter w(dir / "tcp_only.bag", 1000000000000LL);
    const double p[3] = {0, -0.4, 0.34}, q[4] = {0, 0, 0, 1};
    w.ActualTcp(0.0, p, q);
  }
  r = RunCli("import --rosbag " + (dir / "tcp_only.bag").string() + " --out " + (dir / "x").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("tcp_only.bag: no mesh topic (/mpc_controller/state_SOM, /cloth_segmentation/cloth_mesh or "
                               "/cloth_segmentation/cloth_mesh_filtered); topics in the bag: "
                               "/iri_wam_controller/libbarrett_link_tcp (geometry_msgs/PoseStamped)"));
  r = RunCli("import --rosbag " + (dir / "tcp_only.bag").string() + " --mesh-source state_som --out " + (dir / "x").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("tcp_only.bag: no /mpc_controller/state_SOM for --mesh-source state_som"));
  EXPECT_FALSE(fs::exists(dir / "x"));
  r = RunCli("import --rosbag " + (dir / "tcp_only.bag").string() + " --out " + (dir / "x").string() +
             " --topic nonsense=/a");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("--topic nonsense=/a: expected ROLE=NAME"));
}

// The authors' layout (data README §4): a bag with their topics and types built from the
// closed-loop CSVs of the paper's showcase run (cl8: traj 10, Ts 20 ms, Hp 25, W_V 0.2), then
// imported. The pack's state_SOM has only the 4 x 4 sub-mesh of the 13 x 13 state, so this
// bag's state_SOM has size 4; the raw mesh is the full 13 x 13 one. Then the same CSVs read
// directly (import --closed-loop) give the same recordings.
TEST(RosBag, AuthorsClosedLoopLayoutImports) {
  const fs::path run = DataPack() / "closed_loop" / "session_2021_07_14" / "cl8_traj10_ts20_hp25_feedback_w20";
  ASSERT_TRUE(fs::exists(run / "mesh_camera.csv"))
      << "the authors' data pack is missing at " << DataPack() << " (set CLOTHMPC_DATA or put it at ../shared/data)";
  const fs::path dir = FreshDir("rosbag_authors");
  const Csv u = ReadCsv(run / "u_tcp.csv"), tcp = ReadCsv(run / "tcp.csv"), joints = ReadCsv(run / "joints.csv"),
            state = ReadCsv(run / "som_state_4x4.csv"), mesh = ReadCsv(run / "mesh_camera.csv"),
            campose = ReadCsv(run / "camera_pose.csv");
  const int64_t epoch = u.I(0, "stamp_ns");
  auto t = [&](int64_t ns) { return static_cast<double>(ns - epoch) * 1e-9; };
  {
    rosbag_io::RunBagWriter w(dir / "cl8.bag", epoch);
    for (size_t i = 0; i < u.rows.size(); ++i) {
      const double p[3] = {u.D(i, "px"), u.D(i, "py"), u.D(i, "pz")}, q[4] = {u.D(i, "qx"), u.D(i, "qy"), u.D(i, "qz"), u.D(i, "qw")};
      w.DesiredTcp(t(u.I(i, "stamp_ns")), p, q);
    }
    for (size_t i = 0; i < tcp.rows.size(); ++i) {
      const double p[3] = {tcp.D(i, "px"), tcp.D(i, "py"), tcp.D(i, "pz")},
                   q[4] = {tcp.D(i, "qx"), tcp.D(i, "qy"), tcp.D(i, "qz"), tcp.D(i, "qw")};
      w.ActualTcp(t(tcp.I(i, "stamp_ns")), p, q);
    }
    for (size_t i = 0; i < joints.rows.size(); ++i) {
      double q[7];
      for (int j = 0; j < 7; ++j) q[j] = joints.D(i, "q" + std::to_string(j + 1));
      w.Joints(t(joints.I(i, "stamp_ns")), q, 7);
    }
    for (size_t i = 0; i < state.rows.size(); ++i) {
      std::vector<double> p(48), v(48);
      for (int k = 0; k < 16; ++k) {
        for (int a = 0; a < 3; ++a) {
          p[a * 16 + k] = state.D(i, std::string(1, "xyz"[a]) + std::to_string(k));
          v[a * 16 + k] = state.D(i, std::string("v") + "xyz"[a] + std::to_string(k));
        }
      }
      w.SomState(t(state.I(i, "stamp_ns")), t(state.I(i, "rec_ns")), 4, 4, p.data(), v.data());
    }
    for (size_t i = 0; i < mesh.rows.size(); ++i) {
      std::vector<double> p(3 * 169);
      for (int k = 0; k < 169; ++k) {
        for (int a = 0; a < 3; ++a) p[a * 169 + k] = mesh.D(i, std::string(1, "xyz"[a]) + std::to_string(k));
      }
      w.ClothMesh(t(mesh.I(i, "stamp_ns")), t(mesh.I(i, "rec_ns")), 13, 13, p.data());
    }
    const size_t last = campose.rows.size() - 1;
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = Eigen::Quaterniond(campose.D(last, "qw"), campose.D(last, "qx"), campose.D(last, "qy"),
                                    campose.D(last, "qz")).normalized().toRotationMatrix();
    X.translation() << campose.D(last, "px"), campose.D(last, "py"), campose.D(last, "pz");
    w.CameraPose(t(campose.I(last, "rec_ns")), X);
  }

  // state_SOM (the default): the 4 x 4 states as recorded, consecutive duplicates dropped.
  CliResult r = RunCli("import --rosbag " + (dir / "cl8.bag").string() + " --out " + (dir / "rec").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const recording::Recording rec = recording::Read(dir / "rec");
  ASSERT_EQ(rec.grid.n_rows, 4);
  std::vector<size_t> distinct;
  for (size_t i = 0; i < state.rows.size(); ++i) {
    bool same = !distinct.empty();
    for (int k = 0; same && k < 48; ++k) {
      const std::string c = std::string(1, "xyz"[k / 16]) + std::to_string(k % 16);
      same = state.rows[i][state.Col(c)] == state.rows[distinct.back()][state.Col(c)];
    }
    if (!same) distinct.push_back(i);
  }
  ASSERT_EQ(static_cast<size_t>(rec.num_frames()), distinct.size());
  for (size_t f = 0; f < distinct.size(); ++f) {
    const size_t i = distinct[f];
    EXPECT_EQ(rec.t_s[f], t(state.I(i, "stamp_ns")));
    for (int k = 0; k < 16; ++k) {
      for (int a = 0; a < 3; ++a) {
        EXPECT_EQ(rec.positions(a * 16 + k, static_cast<Eigen::Index>(f)),
                  static_cast<double>(static_cast<float>(state.D(i, std::string(1, "xyz"[a]) + std::to_string(k)))));
      }
    }
  }
  ASSERT_TRUE(rec.tcp.has_value());
  ASSERT_EQ(rec.tcp->t_s.size(), tcp.rows.size());
  EXPECT_EQ(rec.tcp->values(100, 0), tcp.D(100, "px"));
  EXPECT_EQ(rec.tcp->values(100, 6), tcp.D(100, "qw"));
  ASSERT_TRUE(rec.grasp.has_value());
  EXPECT_EQ(rec.grasp->t_s.size(), u.rows.size());
  EXPECT_EQ(rec.grasp->t_s[0], 0.0);  // t0 = the first u_TCP stamp
  // The first command: the TCP (0, -0.4, 0.34) holds the corners at (∓0.15, -0.4, 0.25).
  EXPECT_NEAR(rec.grasp->values(0, 0), -0.15, 1e-9);
  EXPECT_NEAR(rec.grasp->values(0, 5), 0.25, 1e-9);
  EXPECT_EQ(ReadCsv(dir / "rec" / "joints.csv").rows.size(), joints.rows.size());

  // The raw 13 x 13 mesh through the authors' recipe with the calibration's last pose reproduces
  // the authors' online states (data README §4 says 99-100 % of the rows within 1e-4 m): each
  // distinct state against the mesh it came from (stamped up to 0.3 s before it). Measured:
  // every state that has its mesh in the recording (231 of 232: the first state predates the
  // first recorded mesh) within 1e-7 m, float32 rounding.
  r = RunCli("import --rosbag " + (dir / "cl8.bag").string() + " --mesh-source cloth_mesh --out " + (dir / "raw").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const recording::Recording raw = recording::ToGrid(recording::Read(dir / "raw"), {4, 4});
  ASSERT_EQ(raw.grid.n_rows, 4);
  EXPECT_EQ(raw.num_frames(), static_cast<int>(mesh.rows.size()));  // no frame left with NaN
  int compared = 0;
  double worst = 0;
  for (size_t f = 0; f < distinct.size(); ++f) {
    const double ts = rec.t_s[f];
    double best = 1e9;
    for (int m = 0; m < raw.num_frames(); ++m) {
      if (raw.t_s[m] > ts + 1e-3 || raw.t_s[m] < ts - 0.3) continue;
      best = std::min(best, (raw.positions.col(m) - rec.positions.col(static_cast<Eigen::Index>(f))).cwiseAbs().maxCoeff());
    }
    if (best > 1e8) continue;  // its mesh came before the recording started
    ++compared;
    worst = std::max(worst, best);
  }
  EXPECT_GE(compared, static_cast<int>(distinct.size()) - 1);
  EXPECT_LT(worst, 2e-7) << "over " << compared << " states";

  // The same run read from its CSVs (`import --closed-loop RUN_DIR`) is the recording its bag
  // gives: the same topics, stamps, float32 values and recipe.
  for (const char* source : {"state_som", "cloth_mesh"}) {
    const fs::path from_csv = dir / (std::string("csv_") + source);
    r = RunCli("import --closed-loop " + run.string() + " --mesh-source " + source + " --out " + from_csv.string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const recording::Recording a = recording::Read(from_csv);
    const recording::Recording b = recording::Read(dir / (std::string(source) == "state_som" ? "rec" : "raw"));
    ASSERT_EQ(a.grid.n_rows, b.grid.n_rows) << source;
    EXPECT_EQ(a.t_s, b.t_s) << source;
    ASSERT_EQ(a.positions.cols(), b.positions.cols()) << source;
    // The raw mesh: within one rounding, because this test's bag got the camera pose as a
    // rotation matrix turned back into a quaternion (RunBagWriter::CameraPose), the CSV import
    // the pack's quaternion itself.
    EXPECT_LE((a.positions - b.positions).cwiseAbs().maxCoeff(), std::string(source) == "state_som" ? 0.0 : 1e-15)
        << source;
    ASSERT_TRUE(a.grasp && b.grasp && a.tcp && b.tcp);
    EXPECT_EQ(a.grasp->t_s, b.grasp->t_s);
    ASSERT_EQ(a.grasp->values.rows(), b.grasp->values.rows());
    EXPECT_EQ((a.grasp->values - b.grasp->values).cwiseAbs().maxCoeff(), 0.0);
    ASSERT_EQ(a.tcp->values.rows(), b.tcp->values.rows());
    EXPECT_EQ((a.tcp->values - b.tcp->values).cwiseAbs().maxCoeff(), 0.0);
    EXPECT_EQ(ReadFile(from_csv / "joints.csv"), ReadFile(dir / (std::string(source) == "state_som" ? "rec" : "raw") / "joints.csv"));
  }
  r = RunCli("import --closed-loop " + dir.string() + " --out " + (dir / "none").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr(dir.string() + ": not a closed-loop run folder"));
  EXPECT_FALSE(fs::exists(dir / "none"));
}

// `import --closed-loop RUN --ts command`: the uniform step `clothmpc diagnose` needs (it replaced
// tools/diagnose/closed_loop_recording.py, which agreed with it to 2.4e-7 m, its CSV rounding):
// every frame the stamped import's states linearly interpolated at frame 0's time + i Ts, Ts the
// command's median step (cl8: 20 ms), every track on the shifted clock.
TEST(RosBag, ClosedLoopImportResampledAtTheRunsStep) {
  const fs::path run = DataPack() / "closed_loop" / "session_2021_07_14" / "cl8_traj10_ts20_hp25_feedback_w20";
  ASSERT_TRUE(fs::exists(run / "som_state_4x4.csv"))
      << "the authors' data pack is missing at " << DataPack() << " (set CLOTHMPC_DATA or put it at ../shared/data)";
  const fs::path dir = FreshDir("rosbag_resampled");
  CliResult r = RunCli("import --closed-loop " + run.string() + " --out " + (dir / "stamped").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = RunCli("import --closed-loop " + run.string() + " --ts command --out " + (dir / "uniform").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const recording::Recording a = recording::Read(dir / "stamped"), b = recording::Read(dir / "uniform");
  EXPECT_DOUBLE_EQ(b.UniformStep(), 0.020);
  EXPECT_EQ(b.t_s.front(), 0.0);
  const double shift = b.meta["rosbag"]["frame0_after_t0_s"].get<double>();
  EXPECT_EQ(shift, std::max(0.0, a.t_s.front()));
  EXPECT_GE(b.t_s.back() + shift, std::min(a.t_s.back(), a.grasp->t_s.back()) - 0.020);
  for (int i = 0; i < b.num_frames(); i += 7) {
    const double t = shift + i * 0.020;
    size_t k = 0;
    while (k + 2 < a.t_s.size() && a.t_s[k + 1] < t) ++k;
    const double w = std::clamp((t - a.t_s[k]) / (a.t_s[k + 1] - a.t_s[k]), 0.0, 1.0);
    const Eigen::VectorXd want = (1 - w) * a.positions.col(static_cast<Eigen::Index>(k)) +
                                 w * a.positions.col(static_cast<Eigen::Index>(k + 1));
    EXPECT_LT((b.positions.col(i) - want).cwiseAbs().maxCoeff(), 1e-12) << "frame " << i;
  }
  ASSERT_TRUE(a.grasp && b.grasp && a.tcp && b.tcp);
  ASSERT_EQ(b.grasp->t_s.size(), a.grasp->t_s.size());
  EXPECT_DOUBLE_EQ(b.grasp->t_s[10], a.grasp->t_s[10] - shift);
  EXPECT_EQ(b.grasp->values, a.grasp->values);
  EXPECT_GE(b.tcp->t_s.front(), -1.0);
  EXPECT_LE(b.tcp->t_s.back(), b.t_s.back() + 1.0);
  // The replay drives by the command on that step (what diagnose aligns).
  r = RunCli("replay configs/validation/linear_com_n4.json --recording " + (dir / "uniform").string() +
             " --drive command --out " + (dir / "replay").string());
  EXPECT_EQ(r.exit_code, 0) << r.err;

  r = RunCli("import --closed-loop " + run.string() + " --ts 0 --out " + (dir / "bad").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("--ts 0: expected a number in"));
  EXPECT_FALSE(fs::exists(dir / "bad"));
}

// The host's vision chain (core/vision: what sensor/ros_mesh feeds on the real robot) and the
// import recipe (core/recording, which reproduces the authors' online states) give the same
// world mesh on every raw 13 x 13 mesh of the showcase run: the same reorder and the same NaN
// fill (per coordinate, in canonical order, in place; the authors' update_som).
TEST(RosBag, VisionChainAgreesWithTheAuthorsRecipeOnTheirRawMeshes) {
  const fs::path run = DataPack() / "closed_loop" / "session_2021_07_14" / "cl8_traj10_ts20_hp25_feedback_w20";
  ASSERT_TRUE(fs::exists(run / "mesh_camera.csv"))
      << "the authors' data pack is missing at " << DataPack() << " (set CLOTHMPC_DATA or put it at ../shared/data)";
  const fs::path dir = FreshDir("vision_vs_recipe");
  const CliResult r = RunCli("import --closed-loop " + run.string() + " --mesh-source cloth_mesh --out " + (dir / "rec").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const recording::Recording rec = recording::Read(dir / "rec");
  const Csv mesh = ReadCsv(run / "mesh_camera.csv"), campose = ReadCsv(run / "camera_pose.csv");
  ASSERT_EQ(static_cast<size_t>(rec.num_frames()), mesh.rows.size());
  const size_t last = campose.rows.size() - 1;
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();
  X_WC.linear() = Eigen::Quaterniond(campose.D(last, "qw"), campose.D(last, "qx"), campose.D(last, "qy"),
                                     campose.D(last, "qz")).normalized().toRotationMatrix();
  X_WC.translation() << campose.D(last, "px"), campose.D(last, "py"), campose.D(last, "pz");
  const int n = 13, N = n * n;
  int with_nan = 0;
  double worst = 0;
  for (size_t i = 0; i < mesh.rows.size(); ++i) {
    Eigen::Matrix3Xd raw(3, N);
    for (int k = 0; k < N; ++k) {
      for (int a = 0; a < 3; ++a) raw(a, k) = static_cast<float>(mesh.D(i, std::string(1, "xyz"[a]) + std::to_string(k)));
    }
    with_nan += raw.hasNaN() ? 1 : 0;
    vision::Reordered o = vision::Reorder(raw, n, n);
    ASSERT_EQ(vision::FillNaN(o.mesh), 0) << "frame " << i;
    for (int k = 0; k < N; ++k) {
      const Eigen::Vector3d p = X_WC * Eigen::Vector3d(o.mesh.p.col(k));
      for (int a = 0; a < 3; ++a) {
        worst = std::max(worst, std::abs(p[a] - rec.positions(a * N + k, static_cast<Eigen::Index>(i))));
      }
    }
  }
  // Measured: 109 of the 231 meshes have missing depths, and the two agree to the bit. The
  // node-wise fill the chain had before (a node with a missing z replaced whole by its
  // neighbours' mean) differed from the authors' states by about 9 mm on 26 of the 232.
  std::cout << "vision chain vs recipe: " << mesh.rows.size() << " meshes, " << with_nan << " with NaN, worst " << worst
            << " m\n";
  EXPECT_GT(with_nan, 0);
  EXPECT_LT(worst, 1e-12) << "over " << mesh.rows.size() << " meshes, " << with_nan << " with NaN";
}

}  // namespace
}  // namespace clothmpc::testing
