// The paper's real control scheme in simulation (configs/default.json and the disturbance
// configs): simulated WAM, simulated RGB-D + the vision chain, EMA + B-SOM, disturbances.
// The runs use solver/sqp to keep the suite short (the shipped configs use Ipopt, the paper's).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "cli_runner.h"

namespace clothmpc::testing {
namespace {

namespace fs = std::filesystem;

const char* const kFast = " -q --set '/solver/plugin=\"solver/sqp\"'";

// log.csv as columns by name ("nan" reads as NaN).
struct Log {
  std::map<std::string, std::vector<double>> col;
  size_t rows() const { return col.empty() ? 0 : col.begin()->second.size(); }
  const std::vector<double>& operator[](const std::string& name) const {
    auto it = col.find(name);
    if (it == col.end()) throw std::runtime_error("log.csv has no column " + name);
    return it->second;
  }
};

Log ReadLog(const fs::path& p) {
  std::istringstream in(ReadFile(p));
  std::string line;
  std::getline(in, line);
  std::vector<std::string> names;
  {
    std::stringstream ls(line);
    std::string cell;
    while (std::getline(ls, cell, ',')) names.push_back(cell);
  }
  Log log;
  while (std::getline(in, line)) {
    std::stringstream ls(line);
    std::string cell;
    for (size_t i = 0; i < names.size() && std::getline(ls, cell, ','); ++i) {
      log.col[names[i]].push_back(std::strtod(cell.c_str(), nullptr));
    }
  }
  return log;
}

const char* const kCorners[6] = {"xL", "xR", "yL", "yR", "zL", "zR"};

// Largest |vision - truth| over the lower-corner coordinates for row i, the truth taken at the
// step that ends at the vision sample's capture time (captures lie on step ends here: the
// camera clock is 30 Hz, the vision node 10 Hz, both multiples of Ts = 20 ms at 0.1 s).
double VisionError(const Log& log, size_t i, double ts_s) {
  const double cap = log["vis_capture_s"][i];
  const long j = std::lround(cap / ts_s) - 1;
  if (j < 0 || static_cast<size_t>(j) >= log.rows()) return 0.0;
  double worst = 0;
  for (const char* c : kCorners) {
    worst = std::max(worst, std::abs(log[std::string("vis_") + c + "_m"][i] -
                                     log[std::string("y_") + c + "_m"][j]));
  }
  return worst;
}

TEST(Scheme, DefaultRunsTheFullSchemeAndCalibratesTheCamera) {
  const fs::path out = FreshDir("scheme_default");
  const CliResult r = RunCli("run configs/default.json" + std::string(kFast) + " --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json k = ReadJson(out / "kpis.json");
  EXPECT_EQ(k["plugins"]["som"], "model/fem_som");
  EXPECT_EQ(k["plugins"]["robot"], "robot/wam_sim");
  EXPECT_EQ(k["plugins"]["sensor"], "sensor/rgbd_sim");
  EXPECT_EQ(k["plugins"]["observer"], "observer/bsom");
  // The calibration ran in simulation: 2 s at 10 Hz, every sample through the gate, and the
  // camera pose it found is the configured one (sensor/rgbd_sim's camera_position_m and the
  // authors' rotation rows) to within the noise (mm, mrad).
  const nlohmann::json& v = k["vision"];
  EXPECT_GE(v["calibration"]["accepted"].get<int>(), 15);
  const nlohmann::json& T = v["T_WC"];
  const double truth_p[3] = {0.1, -1.4, 0.0};
  const double truth_R[3][3] = {{1, 0, 0}, {0, 0, 1}, {0, -1, 0}};
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(T[i][3].get<double>(), truth_p[i], 0.005) << "T_WC translation " << i;
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(T[i][j].get<double>(), truth_R[i][j], 0.01);
  }
  // Vision feedback reached the B-SOM, the robot was never asked for the impossible, the
  // loop tracked (the paper's real runs: 4-6 cm; this simulation is better: no segmentation
  // noise) and never stepped more than the bound.
  EXPECT_GT(k["feedback_accepted"].get<int>(), 200);
  EXPECT_EQ(k["robot_clipped"], 0);
  EXPECT_LT(k["kpi1_m"].get<double>(), 0.05);
  EXPECT_LE(k["max_step_m"].get<double>(), 0.01 + 1e-12);
  const Log log = ReadLog(out / "log.csv");
  // The actual TCP lags the desired one (robot/wam_sim), by cm as on the real robot.
  double lag = 0;
  for (size_t i = 0; i < log.rows(); ++i) {
    lag = std::max(lag, std::hypot(log["tcp_des_x_m"][i] - log["tcp_act_x_m"][i],
                                   log["tcp_des_y_m"][i] - log["tcp_act_y_m"][i],
                                   log["tcp_des_z_m"][i] - log["tcp_act_z_m"][i]));
  }
  EXPECT_GT(lag, 0.005);
  EXPECT_LT(lag, 0.06);
}

TEST(Scheme, IdealSensorReproducesTheSomCornersExactly) {
  const fs::path out = FreshDir("scheme_ideal");
  const CliResult r = RunCli("run configs/default.json" + std::string(kFast) +
                             " --set '/sensor={\"plugin\":\"sensor/ideal\"}' --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_FALSE(ReadJson(out / "kpis.json").contains("vision")) << "world-frame sensor: no chain";
  const Log log = ReadLog(out / "log.csv");
  for (size_t i = 0; i < log.rows(); ++i) {
    for (const char* c : kCorners) {
      ASSERT_EQ(log[std::string("vis_") + c + "_m"][i], log[std::string("y_") + c + "_m"][i])
          << "row " << i << " " << c;
    }
  }
}

// Meshes stamped when published (the authors' camera: sim-vs-real's) reach the B-SOM within a
// step of their stamp, so it blends them without bringing them forward and its grasped
// corners move by W_V times the vision's error. The MPC plans from the command, where the
// gripper holds them: every commanded corner pair keeps the rigid link (it broke by up to
// 1.5 cm when the plan started from the blended corners), and the B-SOM's corners did move.
TEST(Scheme, CornersBlendedFromVisionNeverBreakTheCommandedLink) {
  const fs::path out = FreshDir("scheme_blend");
  const CliResult r = RunCli("run configs/default.json" + std::string(kFast) +
                             " --set '/sensor/stamp=\"publish\"' --set /sensor/latency_s=0.29"
                             " --set /sensor/segmentation_wander_m=[0.012,0.009,0.006] --set /observer/vision_weight=0.5"
                             " --set /reference/trajectory=6 --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json k = ReadJson(out / "kpis.json");
  EXPECT_GT(k["feedback_accepted"].get<int>(), 20);
  EXPECT_EQ(k["solver_failures"], 0);
  EXPECT_LT(k["max_link_error_m"].get<double>(), 1e-8);
}

TEST(Scheme, NoiselessCameraSeesTheSomCornersWithinTwoMillimetres) {
  const fs::path out = FreshDir("scheme_noiseless");
  const CliResult r = RunCli("run configs/default.json" + std::string(kFast) +
                             " --set /sensor/noise=false --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Log log = ReadLog(out / "log.csv");
  double worst = 0;
  int samples = 0;
  for (size_t i = 0; i < log.rows(); ++i) {
    if (log["vis_outcome"][i] < 0 || std::isnan(log["vis_capture_s"][i])) continue;
    worst = std::max(worst, VisionError(log, i, 0.02));
    ++samples;
  }
  EXPECT_GT(samples, 200);
  // sensor/rgbd_sim's grid recovery: ≤ 1.1 mm flat, ≤ 2.2 mm curved (plugin tests); plus the
  // calibration's error (sub-mm) across the whole trajectory.
  EXPECT_LT(worst, 0.004);
}

TEST(Scheme, CameraBlockingNeverLetsACorruptedSampleThrough) {
  const fs::path out = FreshDir("scheme_camera_block");
  const CliResult r = RunCli("run configs/paper/disturbance_camera_block.json" + std::string(kFast) +
                             " --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json k = ReadJson(out / "kpis.json");
  const nlohmann::json cfg = ReadJson(out / "config.resolved.json");
  const nlohmann::json& windows = cfg["disturbances"]["camera_block"];
  ASSERT_EQ(windows.size(), 2u);
  const Log log = ReadLog(out / "log.csv");
  const double gate = cfg["observer"]["max_node_distance_m"].get<double>();
  for (const nlohmann::json& w : windows) {
    const double t0 = w["t_start_s"], t1 = w["t_end_s"];
    int dropped = 0, accepted = 0;
    for (size_t i = 0; i < log.rows(); ++i) {
      const double t = log["t_s"][i], cap = log["vis_capture_s"][i];
      const int outcome = static_cast<int>(log["vis_outcome"][i]);
      if (t < t0 || t > t1 + 0.2) continue;
      if (outcome == 3 || outcome == 4) ++dropped;  // FAR, INVALID (the vision chain's NaN)
      if (outcome == 1 && cap >= t0 && cap <= t1) {
        ++accepted;
        // Whatever got through while the person walked by was the cloth, not the person.
        EXPECT_LT(VisionError(log, i, 0.02), gate) << "accepted at capture " << cap;
      }
    }
    EXPECT_GE(dropped, 5) << "window " << t0 << "-" << t1;
    EXPECT_GT(accepted, 0) << "the camera sees the cloth before and after the person";
  }
  EXPECT_GT(k["vision_unusable"].get<int>() + k["feedback_far"].get<int>(), 10);
  // The command stays smooth: no step beyond the bound.
  EXPECT_LE(k["max_step_m"].get<double>(), 0.01 + 1e-12);
  // Tracking recovers: 2 s after each window the estimate is back on the cloth.
  for (const nlohmann::json& w : windows) {
    const double t = w["t_end_s"].get<double>() + 2.0;
    const size_t i = static_cast<size_t>(std::lround(t / 0.02)) - 1;
    for (const char* c : kCorners) {
      EXPECT_LT(std::abs(log[std::string("est_") + c + "_m"][i] - log[std::string("y_") + c + "_m"][i]),
                0.03)
          << c << " at " << t;
    }
  }
}

TEST(Scheme, HumanPushMovesTheArmAndTheLoopHolds) {
  const fs::path d = FreshDir("scheme_push");
  ASSERT_EQ(RunCli("run configs/paper/disturbance_camera_block.json" + std::string(kFast) + " --out " +
                   (d / "block").string()).exit_code, 0);
  const CliResult r = RunCli("run configs/paper/disturbance_human_push.json" + std::string(kFast) +
                             " --out " + (d / "push").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Log a = ReadLog(d / "block" / "log.csv"), b = ReadLog(d / "push" / "log.csv");
  // The rigid piece pressed 2 cm down at 15 s (0.4 s raised cosine): the actual TCP and the
  // cloth's lower corners drop by the push at its peak.
  const size_t peak = static_cast<size_t>(std::lround(15.2 / 0.02)) - 1;
  EXPECT_NEAR(b["tcp_act_z_m"][peak] - a["tcp_act_z_m"][peak], -0.02, 0.003);
  EXPECT_LT(b["y_zL_m"][peak] - a["y_zL_m"][peak], -0.01);
  // The elbow push (11-15 s) moves the TCP by mm, not cm.
  double elbow = 0;
  for (size_t i = 0; i < a.rows(); ++i) {
    if (a["t_s"][i] < 11 || a["t_s"][i] > 14.9) continue;
    elbow = std::max(elbow, std::hypot(b["tcp_act_x_m"][i] - a["tcp_act_x_m"][i],
                                       b["tcp_act_y_m"][i] - a["tcp_act_y_m"][i],
                                       b["tcp_act_z_m"][i] - a["tcp_act_z_m"][i]));
  }
  EXPECT_GT(elbow, 0.002);
  EXPECT_LT(elbow, 0.02);
  const nlohmann::json k = ReadJson(d / "push" / "kpis.json");
  EXPECT_LT(k["kpi1_m"].get<double>(), 0.05);
}

TEST(Scheme, WindPushesTheCloth) {
  // Wind along +y (away from the camera) on the ideal scheme: the lower corners trail it.
  const std::string base = "run configs/default.json" + std::string(kFast) +
                           " --set '/robot={\"plugin\":\"robot/ideal\"}' --set '/sensor={\"plugin\":\"sensor/ideal\"}'";
  const fs::path d = FreshDir("scheme_wind");
  ASSERT_EQ(RunCli(base + " --out " + (d / "calm").string()).exit_code, 0);
  const CliResult r = RunCli(base + " --set '/disturbances/wind/velocity_m_per_s=[0,3,0]' --set "
                                    "/disturbances/wind/t_start_s=2 --set /disturbances/wind/t_end_s=4 --out " +
                             (d / "wind").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Log a = ReadLog(d / "calm" / "log.csv"), b = ReadLog(d / "wind" / "log.csv");
  const size_t before = static_cast<size_t>(std::lround(1.9 / 0.02)) - 1;
  const size_t during = static_cast<size_t>(std::lround(3.0 / 0.02)) - 1;
  EXPECT_EQ(b["y_yL_m"][before], a["y_yL_m"][before]) << "no wind before 2 s";
  EXPECT_GT(b["y_yL_m"][during] - a["y_yL_m"][during], 0.002) << "the wind blows along +y";
}

TEST(Scheme, ObserverOffsetIsCorrectedByTheVisionFeedback) {
  const fs::path d = FreshDir("scheme_offset");
  ASSERT_EQ(RunCli("run configs/default.json" + std::string(kFast) + " --out " + (d / "base").string())
                .exit_code, 0);
  const CliResult r = RunCli("run configs/default.json" + std::string(kFast) +
                             " --set '/disturbances/observer_offset_m=[0,0.02,0]' --out " +
                             (d / "offset").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Log a = ReadLog(d / "base" / "log.csv"), b = ReadLog(d / "offset" / "log.csv");
  // The B-SOM starts 2 cm off (the whole cloth); W_V = 0.2 pulls it onto the measurements
  // (every 0.1 s) until it is where the unperturbed run's B-SOM is.
  EXPECT_GT(b["est_yL_m"][0] - a["est_yL_m"][0], 0.015);
  const size_t later = static_cast<size_t>(std::lround(4.0 / 0.02)) - 1;
  EXPECT_LT(std::abs(b["est_yL_m"][later] - a["est_yL_m"][later]), 0.002);
}

TEST(Scheme, DisturbancesNeedAComponentThatModelsThem) {
  const fs::path never = FreshDir("scheme_bad") / "out";
  const CliResult a = RunCli("run configs/default.json -q --set '/sensor={\"plugin\":\"sensor/ideal\"}' "
                             "--set '/disturbances/camera_block=[{\"t_start_s\":1}]' --out " + never.string());
  EXPECT_EQ(a.exit_code, 2);
  EXPECT_NE(a.err.find("/disturbances/camera_block"), std::string::npos) << a.err;
  EXPECT_NE(a.err.find("needs a sensor that models occluders"), std::string::npos) << a.err;
  const CliResult b = RunCli("run configs/default.json -q --set '/robot={\"plugin\":\"robot/ideal\"}' "
                             "--set '/disturbances/push=[{\"kind\":\"tcp\"}]' --out " + never.string());
  EXPECT_EQ(b.exit_code, 2);
  EXPECT_NE(b.err.find("needs a robot that models pushes"), std::string::npos) << b.err;
  EXPECT_FALSE(fs::exists(never));
}

}  // namespace
}  // namespace clothmpc::testing
