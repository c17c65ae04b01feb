// The error decomposition on a four-row run folder built here: the struct against the
// differences worked out from the fixture's construction, and each renderer (report.json,
// report.md, the printed tables) against that struct.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "clothmpc/common/error.h"
#include "clothmpc/report/error_decomposition.h"
#include "clothmpc/runner/experiment.h"

namespace clothmpc::report {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;

void Write(const fs::path& file, const std::string& text) {
  std::ofstream(file) << text;
}

std::string Read(const fs::path& file) {
  std::ifstream in(file);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// The run: the TCP stays at the origin with the identity orientation (desired = actual); the
// true lower corners y hang still at (∓0.1, 0, -0.2); the reference climbs 3 mm a row in z from
// them; the camera sees every corner 1 mm off in +x and loses the last row (NaN). A camera
// block covers t = 0.02 s (row 1). So per corner, row r: (e) = (a) = (0, 0, 0.003 r),
// (b) = 0, (c) = (-0.001, 0, 0), (d) = (-0.001, 0, 0.003 r), (f) = (0.001, 0, 0), with
// (c), (d), (f) NaN in row 3.
// The run's config.resolved.json as `clothmpc run` writes it: the shipped default scheme
// validated with the fixture's Δh and camera block (the validator fills every other value).
void WriteResolvedConfig(const fs::path& dir, const std::vector<std::string>& sets) {
  const runner::ValidatedConfig cfg =
      runner::LoadAndValidate(fs::path(CLOTHMPC_SOURCE_DIR) / "configs" / "default.json", sets);
  Write(dir / "config.resolved.json", cfg.doc.value.dump(2) + "\n");
}

const std::vector<std::string> kFixtureSets = {
    "/controller/tcp_offset_m=0.1",
    R"(/disturbances/camera_block=[{"t_start_s": 0.02, "t_end_s": 0.02, "size_m": [0.1, 0.1, 0.1],)"
    R"("center_start_m": [1, 0, 0], "center_end_m": [1, 1, 0]}])"};

fs::path MakeRunFolder(const std::string& name, bool with_y) {
  const fs::path dir = fs::temp_directory_path() / ("clothmpc_report_test_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  WriteResolvedConfig(dir, kFixtureSets);
  Write(dir / "kpis.json", "{\"kpi1_m\": 0.001}\n");
  std::ostringstream log;
  log << "t_s";
  const char* cols[6] = {"xL", "xR", "yL", "yR", "zL", "zR"};
  for (const char* prefix : {"ref_", "y_", "vis_"}) {
    if (std::string(prefix) == "y_" && !with_y) continue;
    for (const char* c : cols) log << "," << prefix << c << "_m";
  }
  for (const char* prefix : {"tcp_des_", "tcp_act_"}) {
    for (const char* c : {"x_m", "y_m", "z_m", "qx", "qy", "qz", "qw"}) log << "," << prefix << c;
  }
  log << ",vis_outcome,robot_clipped_total\n";
  const double outcome[4] = {0, 1, 3, -1}, clipped[4] = {0, 0, 1, 2};
  for (int r = 0; r < 4; ++r) {
    const double y[6] = {-0.1, 0.1, 0, 0, -0.2, -0.2};
    log << 0.02 * r;
    for (int i = 0; i < 6; ++i) log << "," << (i >= 4 ? y[i] + 0.003 * r : y[i]);
    if (with_y) {
      for (double v : y) log << "," << v;
    }
    for (int i = 0; i < 6; ++i) {
      if (r == 3) {
        log << ",nan";
      } else {
        log << "," << (i < 2 ? y[i] + 0.001 : y[i]);
      }
    }
    for (int k = 0; k < 2; ++k) log << ",0,0,0,0,0,0,1";
    log << "," << outcome[r] << "," << clipped[r] << "\n";
  }
  Write(dir / "log.csv", log.str());
  return dir;
}

const Difference& Get(const ErrorDecomposition& d, const std::string& key) {
  const Difference* diff = d.Find(key);
  if (diff == nullptr) throw std::runtime_error("no difference " + key);
  return *diff;
}

TEST(DecomposeRun, GivesTheDifferencesOfTheFixture) {
  const ErrorDecomposition d = DecomposeRun(MakeRunFolder("struct", true));
  EXPECT_EQ(d.rows, 4u);
  EXPECT_DOUBLE_EQ(d.t_last_s, 0.06);
  EXPECT_DOUBLE_EQ(d.tcp_offset_m, 0.1);
  EXPECT_TRUE(d.has_true_corners && d.has_vision && d.has_outcomes);
  EXPECT_FALSE(d.has_estimate);
  EXPECT_NEAR((d.offset_m[0] - Eigen::Vector3d(-0.1, 0, -0.2)).norm(), 0, 1e-15);
  EXPECT_NEAR((d.offset_m[1] - Eigen::Vector3d(0.1, 0, -0.2)).norm(), 0, 1e-15);
  ASSERT_EQ(d.windows.size(), 1u);
  EXPECT_EQ(d.windows[0].kind, "camera_block");
  EXPECT_EQ(d.subsets[kAllRows].rows, 4);
  EXPECT_EQ(d.subsets[kOutsideCameraBlock].rows, 3);

  // (e): z errors 0, 3, 6, 9 mm on both corners.
  const double rmse_e = std::sqrt((0 + 9 + 36 + 81) / 4.0) * 1e-3;
  for (int c = 0; c < 2; ++c) {
    const ErrorStats& e = Get(d, "e_tracking").corner[c][kAllRows];
    EXPECT_EQ(e.rows_used, 4);
    EXPECT_NEAR(e.rmse_m.z(), rmse_e, 1e-12);
    EXPECT_NEAR(e.max_abs_m.z(), 0.009, 1e-12);
    EXPECT_NEAR(e.mean_m.z(), 0.0045, 1e-12);
    EXPECT_DOUBLE_EQ(e.t_max_norm_s, 0.06);
    EXPECT_NEAR(Get(d, "a_mpc").corner[c][kAllRows].rmse_m.z(), rmse_e, 1e-12);
    EXPECT_NEAR(Get(d, "b_robot").corner[c][kAllRows].rmse_norm_m, 0, 1e-15);
  }
  EXPECT_NEAR(d.kpi1_from_log_m, rmse_e, 1e-12);
  // (d) loses row 3 to the NaN vision; outside the camera block also row 1: z 0 and 6 mm.
  const Difference& total = Get(d, "d_total");
  EXPECT_EQ(total.corner[0][kAllRows].rows_used, 3);
  EXPECT_EQ(total.corner[0][kAllRows].rows_excluded_nan, 1);
  EXPECT_NEAR(total.corner[0][kAllRows].mean_m.x(), -0.001, 1e-12);
  EXPECT_EQ(total.corner[1][kOutsideCameraBlock].rows_used, 2);
  EXPECT_NEAR(total.corner[1][kOutsideCameraBlock].rmse_m.z(), 0.006 / std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(Get(d, "f_vision").corner[1][kAllRows].mean_m.x(), 0.001, 1e-12);
  // Desired = actual orientation: (b) orientation is zero on every row.
  const Difference& bo = Get(d, "b_orientation");
  EXPECT_TRUE(bo.tcp_level);
  EXPECT_EQ(bo.angle[kAllRows].rows_used, 4);
  EXPECT_NEAR(bo.angle[kAllRows].max_rad, 0, 1e-12);
  ASSERT_TRUE(d.vision_outcomes.has_value());
  EXPECT_EQ(d.vision_outcomes->rows[0], 1);  // none
  EXPECT_EQ(d.vision_outcomes->rows[4], 1);  // far
  EXPECT_EQ(d.vision_outcomes->rejected, 1);
  ASSERT_TRUE(d.robot_clipped_total.has_value());
  EXPECT_EQ(*d.robot_clipped_total, 2.0);
}

TEST(DecomposeRun, WithoutTrueCornersTakesTheOffsetFromVisionAndLeavesOutTracking) {
  const ErrorDecomposition d = DecomposeRun(MakeRunFolder("no_y", false));
  EXPECT_FALSE(d.has_true_corners);
  EXPECT_NEAR((d.offset_m[0] - Eigen::Vector3d(-0.099, 0, -0.2)).norm(), 0, 1e-15);
  EXPECT_THAT(Get(d, "e_tracking").unavailable, HasSubstr("no y_*_m columns"));
  EXPECT_TRUE(Get(d, "d_total").unavailable.empty());
  EXPECT_TRUE(std::isnan(d.kpi1_from_log_m));
  const std::string text = ToText(d, Corners::kBoth);
  EXPECT_THAT(text, HasSubstr("(e) tracking (KPI1): n/a, log.csv has no y_*_m columns"));
  EXPECT_THAT(ToJson(d)["differences"]["e_tracking"], ::testing::Not(::testing::IsNull()));
  EXPECT_TRUE(ToJson(d)["differences"]["e_tracking"].contains("unavailable"));
  EXPECT_TRUE(ToJson(d)["kpi1_from_log_m"].is_null());
}

// The run's settings are read as a run reads its config (runner::ReadRunRecord): a Δh that is
// not a number is refused with the file and the pointer.
TEST(DecomposeRun, RefusesARunWhoseTcpOffsetIsNotANumber) {
  const fs::path dir = MakeRunFolder("bad_dh", true);
  std::string text = Read(dir / "config.resolved.json");
  const std::string dh = "\"tcp_offset_m\": 0.1";
  ASSERT_NE(text.find(dh), std::string::npos) << text;
  text.replace(text.find(dh), dh.size(), "\"tcp_offset_m\": \"9 cm\"");
  Write(dir / "config.resolved.json", text);
  try {
    DecomposeRun(dir);
    FAIL() << "a string /controller/tcp_offset_m was accepted";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr((dir / "config.resolved.json").string()));
    EXPECT_THAT(e.what(), HasSubstr("/controller/tcp_offset_m = \"9 cm\""));
  }
  EXPECT_THROW(ParseCorners("top"), InputError);
}

TEST(Renderers, JsonHoldsTheStruct) {
  const ErrorDecomposition d = DecomposeRun(MakeRunFolder("json", true));
  const nlohmann::json j = ToJson(d);
  EXPECT_EQ(j["format"], "clothmpc-report/1");
  EXPECT_EQ(j["rows"], 4);
  EXPECT_EQ(j["subsets"]["outside_camera_block"]["rows"], 3);
  EXPECT_DOUBLE_EQ(j["differences"]["e_tracking"]["left"]["all"]["rmse_m"]["z"].get<double>(),
                   Get(d, "e_tracking").corner[0][kAllRows].rmse_m.z());
  EXPECT_EQ(j["differences"]["d_total"]["right"]["all"]["rows_excluded_nan"], 1);
  EXPECT_EQ(j["differences"]["b_orientation"]["tcp"]["all"]["angle"]["rows_used"], 4);
  EXPECT_EQ(j["vision_outcome_rows"]["far"], 1);
  EXPECT_EQ(j["vision_rejected_rows"], 1);
  EXPECT_EQ(j["windows"].size(), 1u);
  EXPECT_DOUBLE_EQ(j["kpis"]["kpi1_m"].get<double>(), 0.001);
  EXPECT_DOUBLE_EQ(j["kpi1_from_log_m"].get<double>(), d.kpi1_from_log_m);
}

TEST(Renderers, MarkdownShowsTheCornersAskedFor) {
  const ErrorDecomposition d = DecomposeRun(MakeRunFolder("md", true));
  const std::string md = ToMarkdown(d, Corners::kLeft);
  EXPECT_THAT(md, HasSubstr("## left lower corner (offset [-100.0, 0.0, -200.0] mm)"));
  EXPECT_THAT(md, Not(HasSubstr("## right lower corner")));
  // (e) left, all rows: RMSE z = sqrt(31.5) mm, max z 9 mm, four rows.
  EXPECT_THAT(md, HasSubstr("| (e) tracking (KPI1) | 0.000 | 0.000 | 5.612 | 0.000 | 0.000 | 9.000 | 5.612 | 9.000 | 4 |"));
  EXPECT_THAT(md, HasSubstr("| (d) total | 1.000 | 0.000 |"));
  EXPECT_THAT(md, HasSubstr("3 (1 NaN) |"));
  EXPECT_THAT(md, HasSubstr("## Outside the disturbance windows"));
  EXPECT_THAT(md, HasSubstr("- camera_block 0.020 .. 0.020 s"));
  EXPECT_THAT(md, HasSubstr("KPI1 1.000 mm (kpis.json, with t = 0), 5.612 mm from (e) over the logged rows; "
                            "vision outcomes per row: passed 1, accepted 1, late 0, far 1, invalid 0; robot clipped 2.0."));
}

TEST(Renderers, TextAlignsTheTablesOfTheCornersAskedFor) {
  const ErrorDecomposition d = DecomposeRun(MakeRunFolder("text", true));
  const std::string text = ToText(d, Corners::kRight);
  EXPECT_THAT(text, HasSubstr("clothmpc report "));
  EXPECT_THAT(text, HasSubstr("  4 rows, t 0.000 .. 0.060 s, Δh 0.100 m\n"));
  EXPECT_THAT(text, HasSubstr("right lower corner [mm], offset [100.0, 0.0, -200.0] mm"));
  EXPECT_THAT(text, Not(HasSubstr("left lower corner")));
  EXPECT_THAT(text, HasSubstr("right (d) total, no camera block"));
  // Every row of the corner table is as wide as its header (the columns are aligned).
  auto width = [](const std::string& s) {
    size_t n = 0;
    for (unsigned char ch : s) n += (ch & 0xC0) != 0x80;
    return n;
  };
  std::istringstream in(text);
  std::string line, head;
  while (std::getline(in, line)) {
    if (line.rfind("  difference", 0) == 0 && head.empty()) {
      head = line;
    } else if (!head.empty() && line.rfind("  (e) tracking", 0) == 0) {
      EXPECT_EQ(width(line), width(head)) << line;
      break;
    }
  }
  EXPECT_FALSE(head.empty());
}

TEST(Renderers, WriteReportWritesJsonAndMarkdown) {
  const fs::path dir = MakeRunFolder("write", true);
  const ErrorDecomposition d = DecomposeRun(dir);
  WriteReport(dir, d, Corners::kBoth);
  EXPECT_EQ(nlohmann::json::parse(Read(dir / "report.json")), ToJson(d));
  EXPECT_EQ(Read(dir / "report.md"), ToMarkdown(d, Corners::kBoth));
  EXPECT_EQ(WriteRunReport(dir), ToJson(d));
}

}  // namespace
}  // namespace clothmpc::report
