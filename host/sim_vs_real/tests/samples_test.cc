// The pieces of sim-vs-real that need no simulation: the pack's closed-loop index read by its
// header, the exact number text of the comparison's logs, and a run folder in the report's form
// that clothmpc report's decomposition reads back.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "clothmpc/common/error.h"
#include "clothmpc/common/paths.h"
#include "clothmpc/recording/pack_import.h"
#include "clothmpc/report/error_decomposition.h"
#include "clothmpc/sim_vs_real/closed_loop_index.h"
#include "samples.h"

namespace clothmpc::sim_vs_real {
namespace {

using ::testing::HasSubstr;

fs::path Folder(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("clothmpc_sim_vs_real_test_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

TEST(ReadClosedLoopIndex, ReadsTheColumnsByTheirNames) {
  const fs::path file = Folder("index") / "index.csv";
  std::ofstream(file) << "session,experiment,note,traj,Ts_s,Hp,W_V,naive_KPI1_m\n"
                         "s1,e1,\"a, b\",10,0.02,25,0.2,0.0823\n"
                         "s1,e2,,12,0.025,20,1,\n";
  const std::vector<ClosedLoopIndexRow> rows = ReadClosedLoopIndex(file);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].session, "s1");
  EXPECT_EQ(rows[0].experiment, "e1");
  EXPECT_EQ(rows[0].traj, 10);
  EXPECT_DOUBLE_EQ(rows[0].ts_s, 0.02);
  EXPECT_EQ(rows[0].hp, 25);
  EXPECT_DOUBLE_EQ(rows[0].w_v, 0.2);
  EXPECT_DOUBLE_EQ(rows[0].naive_kpi1_m, 0.0823);
  EXPECT_EQ(rows[0].line, 2);
  EXPECT_TRUE(std::isnan(rows[1].naive_kpi1_m));
  EXPECT_EQ(rows[1].line, 3);
}

TEST(ReadClosedLoopIndex, RefusesAMissingColumnAndABadRowWithTheirLine) {
  const fs::path dir = Folder("bad_index");
  std::ofstream(dir / "a.csv") << "session,experiment,traj,Ts_s,Hp\n";
  EXPECT_THROW(ReadClosedLoopIndex(dir / "a.csv"), InputError);
  std::ofstream(dir / "b.csv") << "session,experiment,traj,Ts_s,Hp,W_V,naive_KPI1_m\ns,e,10,0.02,25,0.2,x\n";
  try {
    ReadClosedLoopIndex(dir / "b.csv");
    FAIL() << "a naive_KPI1_m of x was accepted";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("b.csv:2: naive_KPI1_m = \"x\""));
  }
}

TEST(Exact, ReadsBackToTheSameDouble) {
  for (double v : {0.1, 1.0 / 3.0, -2.5e-7, 12345.678901234567}) EXPECT_EQ(std::strtod(Exact(v).c_str(), nullptr), v) << v;
  EXPECT_EQ(Exact(0.1), "0.1");
  EXPECT_EQ(Exact(std::numeric_limits<double>::quiet_NaN()), "nan");
  EXPECT_EQ(Fmt(std::numeric_limits<double>::infinity(), "%.1f"), "–");
  EXPECT_EQ(Fmt(0.25, "%.1f"), "0.2");
}

// Three samples of a still cloth with the reference 2 mm above the seen corners: clothmpc
// report's decomposition of the folder gives (d) = (0, 0, 2 mm) and, without y, no (e).
TEST(WriteReportFolder, IsARunFolderThatClothmpcReportReads) {
  std::vector<Sample> samples(3);
  for (int k = 0; k < 3; ++k) {
    Sample& s = samples[k];
    s.t_s = kStatePeriodS * k;
    s.vis << -0.1, 0.1, 0, 0, -0.2, -0.2;
    s.ref = s.vis;
    s.ref[4] += 0.002, s.ref[5] += 0.002;
    s.des << 0, 0, 0, 0, 0, 0, 1;
    s.act = s.des;
  }
  const fs::path dir = Folder("report_folder") / "real";
  WriteReportFolder(dir, samples, false, {{"controller", {{"tcp_offset_m", 0.09}}}}, {{"kpi1_m", 0.002}});
  const report::ErrorDecomposition d = report::DecomposeRun(dir);
  EXPECT_EQ(d.rows, 3u);
  EXPECT_FALSE(d.has_true_corners);
  const report::Difference* total = d.Find("d_total");
  ASSERT_NE(total, nullptr);
  EXPECT_EQ(total->corner[0][report::kAllRows].rows_used, 3);
  EXPECT_NEAR(total->corner[0][report::kAllRows].mean_m.z(), 0.002, 1e-12);
  EXPECT_NEAR(total->corner[1][report::kAllRows].rmse_m.x(), 0, 1e-12);
  EXPECT_FALSE(d.Find("e_tracking")->unavailable.empty());
}

// The seen offset is read at the first sample with both a vision state and a measured TCP, per
// corner; moving the vision by the difference of two runs' offsets gives the second run the
// first's, and moves every later sample by the same.
TEST(SeenOffset, IsTheFirstCompleteSamplesVisionMinusTcpAndVisionMovedShiftsEverySample) {
  std::vector<Sample> a(3), b(3);
  for (int k = 0; k < 3; ++k) {
    for (std::vector<Sample>* run : {&a, &b}) {
      Sample& s = (*run)[k];
      s.t_s = kStatePeriodS * k;
      s.act << 0.01 * k, -0.4, 0.34, 0, 0, 0, 1;
      s.des = s.act;
      s.ref.setConstant(0.1 * k);
    }
    a[k].vis << -0.15 + 0.01 * k, 0.15 + 0.01 * k, -0.40, -0.40, -0.05, -0.05;  // [xL xR yL yR zL zR]
    b[k].vis << -0.13 + 0.01 * k, 0.12 + 0.01 * k, -0.41, -0.39, -0.01, -0.02;
  }
  a[0].vis[0] = kNaN;  // the first complete sample of a is its second
  const Vec6 oa = SeenOffset(a), ob = SeenOffset(b);
  EXPECT_NEAR(oa[0], -0.15 + 0.01 - 0.01, 1e-15);  // left x: vis - TCP at k = 1
  EXPECT_NEAR(oa[5], -0.05 - 0.34, 1e-15);         // right z
  EXPECT_NEAR(ob[3], 0.12 - 0.0, 1e-15);           // right x at k = 0
  EXPECT_NEAR(ob[1], -0.41 + 0.4, 1e-15);          // left y
  const std::vector<Sample> moved = VisionMoved(b, oa - ob);
  EXPECT_LT((SeenOffset(moved) - oa).norm(), 1e-15);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(moved[k].vis[1] - b[k].vis[1], oa[3] - ob[3], 1e-15);  // xR by the right corner's x
    EXPECT_NEAR(moved[k].vis[4] - b[k].vis[4], oa[2] - ob[2], 1e-15);  // zL by the left corner's z
    EXPECT_EQ(moved[k].ref, b[k].ref);
  }
  std::vector<Sample> none(2);
  EXPECT_THROW(SeenOffset(none), RuntimeError);
}

// A commanded TCP that follows a moving reference 0.33 s late (between two samples of the 50 ms
// grid) is found so, within a few ms; on time, 0; the vertical offset of the TCP does not count.
TEST(CommandLagS, IsTheShiftThatBestAlignsTheCommandWithTheReference) {
  const auto midpoint_at = [](double t) { return Eigen::Vector2d(0.1 * std::sin(1.3 * t), -0.4 + 0.05 * std::sin(0.7 * t + 1)); };
  for (double lag : {0.0, 0.33}) {
    std::vector<Sample> samples(300);
    for (size_t i = 0; i < samples.size(); ++i) {
      Sample& s = samples[i];
      s.t_s = kStatePeriodS * static_cast<double>(i);
      const Eigen::Vector2d m = midpoint_at(s.t_s), late = midpoint_at(s.t_s - lag);
      s.ref << m.x() - 0.15, m.x() + 0.15, m.y(), m.y(), -0.05, -0.05;
      s.des << late.x(), late.y(), 0.34, 0, 0, 0, 1;
    }
    EXPECT_NEAR(CommandLagS(samples), lag, 0.005) << lag;
  }
  EXPECT_TRUE(std::isnan(CommandLagS(std::vector<Sample>(5))));
}

TEST(ReferenceLate, TakesTheRowOfTheEarlierTimeClampedToTheReference) {
  reference::Trajectory ref;
  for (int k = 0; k < 10; ++k) ref.rows.push_back(Vec6::Constant(k));
  std::vector<Sample> samples(3);
  samples[0].t_s = 0.0, samples[1].t_s = 0.11, samples[2].t_s = 0.3;
  const std::vector<Sample> late = ReferenceLate(samples, ref, 0.02, 0.05);
  EXPECT_EQ(late[0].ref[0], 0);  // before the reference: its first row
  EXPECT_EQ(late[1].ref[0], 3);  // (0.11 - 0.05) / 0.02 = 3
  EXPECT_EQ(late[2].ref[0], 9);  // row 12 or 13, clamped to the last row
}

TEST(RecordedCameraPose, IsTheLastRowAndNoFileIsNoPose) {
  const fs::path dir = Folder("camera_pose");
  Eigen::Isometry3d pose;
  EXPECT_FALSE(RecordedCameraPose(dir, &pose));
  // A quarter turn about x (the camera looking along world +y), slightly off unit length.
  const double c = std::sqrt(0.5) * 1.0001;
  std::ofstream(dir / "camera_pose.csv") << "rec_ns,px,py,pz,qx,qy,qz,qw\n"
                                          << "1,9,9,9,0,0,0,1\n"
                                          << "2,-0.08,-1.6,0.13," << -c << ",0,0," << c << "\n";
  ASSERT_TRUE(RecordedCameraPose(dir, &pose));
  EXPECT_EQ(pose.translation(), Eigen::Vector3d(-0.08, -1.6, 0.13));
  Eigen::Matrix3d want;
  want << 1, 0, 0, 0, 0, 1, 0, -1, 0;  // the authors' T_RC: camera z (depth) along world +y
  EXPECT_LT((pose.linear() - want).norm(), 1e-12);
  std::ofstream(dir / "camera_pose.csv") << "rec_ns,px,py,pz,qx,qy,qz,qw\n1,0,0,0,0,0,0,0\n";
  EXPECT_THROW(RecordedCameraPose(dir, &pose), InputError);
}

// A raw mesh of a 0.27 m square 1.2 m in front of the camera: 1.5 cm short of 0.30 m per side,
// 525 x 0.015 / 1.2 = 6.5625 px; a frame with a hidden corner is skipped, the others averaged.
TEST(SeenBandPx, IsTheSideShortfallInPixelsAtTheClothsDepth) {
  const fs::path dir = Folder("seen_band");
  const int n = 3;
  std::ofstream out(dir / "mesh.csv");
  out << "rec_ns,stamp_ns,seq,n";
  for (const char* a : {"x", "y", "z"}) {
    for (int k = 0; k < n * n; ++k) out << "," << a << k;
  }
  out << "\n";
  for (int f = 0; f < 3; ++f) {
    out << f << "," << f << "," << f << "," << n;
    for (int axis = 0; axis < 3; ++axis) {
      for (int k = 0; k < n * n; ++k) {
        const int a = k % n, b = k / n;  // raw order: a down the image, b across
        const double v = axis == 0 ? -0.135 + 0.135 * b : axis == 1 ? -0.135 + 0.135 * a : 1.2;
        if (f == 0 && axis == 2 && k == n - 1) {
          out << ",nan";  // frame 0: a corner without depth
        } else {
          out << "," << v;
        }
      }
    }
    out << "\n";
  }
  out.close();
  const recording::Recording raw = recording::ReadPackMesh(dir / "mesh.csv");
  EXPECT_NEAR(SeenBandPx(raw, 0.30, 525.0), 525.0 * 0.015 / 1.2, 1e-9);
  EXPECT_NEAR(SeenBandPx(raw, 0.27, 525.0), 0.0, 1e-9);
}

TEST(SeenLowerWidthM, IsTheMeanLowerEdgeOfTheFirstCompleteSamples) {
  std::vector<Sample> s(4);
  for (int k = 0; k < 4; ++k) s[k].vis << -0.13, 0.13 + 0.01 * k, -0.4, -0.4, 0, 0;
  s[0].vis[5] = kNaN;
  EXPECT_NEAR(SeenLowerWidthM(s, 2), 0.275, 1e-12);  // samples 1 and 2: 0.27 and 0.28
  EXPECT_TRUE(std::isnan(SeenLowerWidthM(std::vector<Sample>(2))));
}

// A grasp moving on a curve, seen by a camera whose meshes show it 0.27 s before their stamps
// (a constant grasp offset on top, frames at jittered times): the age is found within 5 ms.
TEST(VisionAgeS, IsHowOldTheGraspTheMeshShowsIsAtItsStamp) {
  const fs::path dir = Folder("vision_age");
  const auto tcp_at = [](double t) { return Eigen::Vector3d(0.1 * std::sin(1.1 * t), -0.4 + 0.05 * std::sin(0.6 * t), 0.3 + 0.04 * std::cos(0.9 * t)); };
  {
    std::ofstream tcp(dir / "tcp.csv");
    tcp << "rec_ns,stamp_ns,seq,px,py,pz,qx,qy,qz,qw\n";
    for (int k = 0; k <= 400; ++k) {
      const double t = 0.05 * k;
      const Eigen::Vector3d p = tcp_at(t);
      tcp << static_cast<long long>(t * 1e9) << "," << static_cast<long long>(t * 1e9) << "," << k << "," << p.x() << "," << p.y() << ","
          << p.z() << ",0,0,0,1\n";
    }
  }
  {
    std::ofstream mesh(dir / "mesh.csv");
    const int n = 2;
    mesh << "rec_ns,stamp_ns,seq,n";
    for (const char* a : {"x", "y", "z"}) {
      for (int k = 0; k < n * n; ++k) mesh << "," << a << k;
    }
    mesh << "\n";
    double t = 1.0;
    for (int f = 0; t < 19.0; ++f, t += 0.08 + 0.045 * ((f * 7) % 10) / 10.0) {
      const Eigen::Vector3d g = tcp_at(t - 0.27) + Eigen::Vector3d(0, 0.01, -0.09);  // the grasped corners' midpoint
      // corners: upper two at the grasp +- 0.15 m in x, lower two 0.3 m below
      const Eigen::Vector3d c[4] = {g + Eigen::Vector3d(-0.15, 0, 0), g + Eigen::Vector3d(-0.15, 0, -0.3),
                                    g + Eigen::Vector3d(0.15, 0, 0), g + Eigen::Vector3d(0.15, 0, -0.3)};
      mesh << static_cast<long long>(t * 1e9) << "," << static_cast<long long>(t * 1e9) << "," << f << "," << n;
      for (int a = 0; a < 3; ++a) {
        for (int k = 0; k < 4; ++k) mesh << "," << c[k][a];
      }
      mesh << "\n";
    }
  }
  EXPECT_NEAR(VisionAgeS(dir / "mesh.csv", dir / "tcp.csv", Eigen::Isometry3d::Identity()), 0.27, 0.005);
}

// The raw meshes of a session of the pack's cloth_id/ (not its calibration), sorted by name.
std::vector<fs::path> SessionMeshes(const fs::path& session) {
  std::vector<fs::path> files;
  for (const fs::directory_entry& e : fs::directory_iterator(session)) {
    const std::string name = e.path().filename().string();
    if (name.size() > 9 && name.substr(name.size() - 9) == "_mesh.csv" && name.find("calibration") == std::string::npos) {
      files.push_back(e.path());
    }
  }
  std::sort(files.begin(), files.end());
  return files;
}

// Sorts `values` and prints their median and range; returns the (upper) median.
double PrintedMedian(std::vector<double>& values, const char* format) {
  std::sort(values.begin(), values.end());
  const double median = values[values.size() / 2];
  std::printf(format, values.size(), median, values.front(), values.back());
  return median;
}

// The band sim-vs-real gives its simulated camera (compare.cc kRealSegmentationErosionPx): the
// real segmentation's, measured on the pack's two open-loop sessions (the cloth at rest before
// each motion), none of which is a closed-loop run that sim-vs-real compares.
TEST(SeenBand, TheRealSegmentationMissesAboutSixPixelsOfTheClothsOutline) {
  const fs::path data = DataDir();
  ASSERT_FALSE(data.empty()) << "the authors' data pack is missing ($CLOTHMPC_DATA, else ../shared/data); this test did not run";
  std::vector<double> bands;
  for (const char* session : {"valid_2021_05_27", "train_2021_06_23"}) {
    for (const fs::path& mesh : SessionMeshes(data / "cloth_id" / session)) {
      const double band = SeenBandPx(recording::ReadPackMesh(mesh), 0.30, 525.0);
      std::printf("%s/%s: %.2f px\n", session, mesh.filename().c_str(), band);
      ASSERT_TRUE(std::isfinite(band)) << mesh;
      bands.push_back(band);
    }
  }
  ASSERT_EQ(bands.size(), 32u);  // 11 of 2021-05-27 (n 10), 21 of 2021-06-23 (n 4, 7, 13)
  EXPECT_NEAR(PrintedMedian(bands, "median over %zu recordings: %.2f px (range %.2f to %.2f)\n"), 6.0, 0.5);
  EXPECT_GT(bands.front(), 3.0);
  EXPECT_LT(bands.back(), 12.0);
}

// The age sim-vs-real gives its simulated camera (compare.cc kRealVisionAgeS): on the pack's
// 2021-06-23 open-loop session, the only one with the measured TCP beside the meshes, how old
// the grasp the mesh shows is at its stamp. The closed-loop runs are printed beside, as a check.
TEST(SeenAge, TheRealMeshesShowTheGraspAboutThreeTenthsOfASecondBeforeTheirStamp) {
  const fs::path data = DataDir();
  ASSERT_FALSE(data.empty()) << "the authors' data pack is missing ($CLOTHMPC_DATA, else ../shared/data); this test did not run";
  const fs::path session = data / "cloth_id" / "train_2021_06_23";
  std::vector<double> ages;
  for (const fs::path& mesh : SessionMeshes(session)) {
    const std::string name = mesh.filename().string();
    const std::string stem = name.substr(0, name.size() - 9);
    const std::string n = stem.substr(0, stem.find('_'));
    const double age = VisionAgeS(mesh, session / (stem + "_tcp.csv"), recording::ReadCameraPose(session / (n + "_calibration_campose.csv")));
    std::printf("train_2021_06_23/%s: %.3f s\n", stem.c_str(), age);
    ASSERT_TRUE(std::isfinite(age)) << stem;
    ages.push_back(age);
  }
  ASSERT_EQ(ages.size(), 21u);
  EXPECT_NEAR(PrintedMedian(ages, "median over %zu recordings: %.3f s (range %.3f to %.3f)\n"), 0.29, 0.02);
  EXPECT_GT(ages.front(), 0.2);
  EXPECT_LT(ages.back(), 0.4);
  for (const char* run : {"session_2021_07_14/cl8_traj10_ts20_hp25_feedback_w20", "session_2021_07_15/cl5_traj10_ts15_hp30_w50"}) {
    const fs::path dir = data / "closed_loop" / run;
    Eigen::Isometry3d pose;
    ASSERT_TRUE(RecordedCameraPose(dir, &pose)) << run;
    const double age = VisionAgeS(dir / "mesh_camera.csv", dir / "tcp.csv", pose);
    std::printf("%s (closed loop, a check): %.3f s\n", run, age);
    EXPECT_GT(age, 0.15) << run;
    EXPECT_LT(age, 0.45) << run;
  }
}

// The wander sim-vs-real gives its simulated camera (compare.cc kRealVisionWander*): on the
// same session, once the 0.29 s age is taken out, how much the grasp the mesh shows still moves
// against the measured one, per camera axis, and how long that lasts.
TEST(SeenWander, TheRealMeshesGraspWandersAboutACentimetreForASixthOfASecond) {
  const fs::path data = DataDir();
  ASSERT_FALSE(data.empty()) << "the authors' data pack is missing ($CLOTHMPC_DATA, else ../shared/data); this test did not run";
  const fs::path session = data / "cloth_id" / "train_2021_06_23";
  std::vector<double> sx, sy, sz, tau;
  for (const fs::path& mesh : SessionMeshes(session)) {
    const std::string name = mesh.filename().string();
    const std::string stem = name.substr(0, name.size() - 9);
    const std::string n = stem.substr(0, stem.find('_'));
    const VisionWander w = VisionWanderAt(mesh, session / (stem + "_tcp.csv"),
                                          recording::ReadCameraPose(session / (n + "_calibration_campose.csv")), 0.29);
    std::printf("train_2021_06_23/%s: sigma (%.1f, %.1f, %.1f) mm, %.3f s\n", stem.c_str(), 1e3 * w.sigma_m.x(), 1e3 * w.sigma_m.y(),
                1e3 * w.sigma_m.z(), w.correlation_s);
    sx.push_back(w.sigma_m.x()), sy.push_back(w.sigma_m.y()), sz.push_back(w.sigma_m.z()), tau.push_back(w.correlation_s);
  }
  ASSERT_EQ(sx.size(), 21u);
  EXPECT_NEAR(PrintedMedian(sx, "camera x: median over %zu recordings %.4f m (range %.4f to %.4f)\n"), 0.012, 0.003);
  EXPECT_NEAR(PrintedMedian(sy, "camera y: median over %zu recordings %.4f m (range %.4f to %.4f)\n"), 0.009, 0.003);
  EXPECT_NEAR(PrintedMedian(sz, "camera z: median over %zu recordings %.4f m (range %.4f to %.4f)\n"), 0.006, 0.003);
  EXPECT_NEAR(PrintedMedian(tau, "correlation: median over %zu recordings %.3f s (range %.3f to %.3f)\n"), 0.16, 0.08);
}

}  // namespace
}  // namespace clothmpc::sim_vs_real
