// `clothmpc sim-vs-real`: the simulated scheme run as one of the authors' real closed-loop runs
// (data pack), both tracking errors computed the same way; the real one against the pack's
// naive_KPI1_m and an independent computation of the pack's recipe; resume; bad input.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "cli_runner.h"

namespace clothmpc::testing {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// The shortest run of the pack: trajectory 12 (800 rows) at Ts 25 ms, 20 s.
const std::string kExperiment = "cl10_traj12_ts25_hp20_feedback_w10";
const fs::path kRun = fs::path("closed_loop") / "session_2021_07_14" / kExperiment;

std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> f;
  std::stringstream s(line);
  for (std::string x; std::getline(s, x, ',');) f.push_back(x);
  if (!line.empty() && line.back() == ',') f.emplace_back();
  return f;
}

// A CSV with a header as rows of name -> text.
std::vector<std::map<std::string, std::string>> ReadCsv(const fs::path& file) {
  std::stringstream in(ReadFile(file));
  std::string line;
  std::getline(in, line);
  const std::vector<std::string> head = Split(line);
  std::vector<std::map<std::string, std::string>> rows;
  while (std::getline(in, line)) {
    const std::vector<std::string> f = Split(line);
    std::map<std::string, std::string> row;
    for (size_t i = 0; i < head.size() && i < f.size(); ++i) row[head[i]] = f[i];
    rows.push_back(row);
  }
  return rows;
}

// The pack README's naive KPI1, computed here from the run's CSVs without the project's code:
// the lower corners (nodes 0, 3) of each som_state_4x4 row against reference row
// round((stamp - t0) / Ts), t0 the first u_tcp stamp, over the states from t0 to the end of the
// reference; per-coordinate RMSE, then (|e_L| + |e_R|) / 2.
double NaiveKpi1(const fs::path& run, const fs::path& ref_l, const fs::path& ref_r, double ts_s) {
  auto rows_of = [](const fs::path& f) {
    std::vector<std::vector<double>> rows;
    std::stringstream in(ReadFile(f));
    for (std::string line; std::getline(in, line);) {
      std::vector<double> v;
      for (const std::string& x : Split(line)) v.push_back(std::stod(x));
      rows.push_back(v);
    }
    return rows;
  };
  const auto left = rows_of(ref_l), right = rows_of(ref_r);
  const auto u = ReadCsv(run / "u_tcp.csv");
  const double t0 = std::stod(u.front().at("stamp_ns"));
  double sq[6] = {0, 0, 0, 0, 0, 0};
  int n = 0;
  for (const auto& s : ReadCsv(run / "som_state_4x4.csv")) {
    const double t = (std::stod(s.at("stamp_ns")) - t0) * 1e-9;
    const long k = std::lround(t / ts_s);
    if (t < 0 || k > static_cast<long>(left.size()) - 1) continue;
    for (int a = 0; a < 3; ++a) {
      const char* axis[3] = {"x", "y", "z"};
      sq[a] += std::pow(std::stod(s.at(std::string(axis[a]) + "0")) - left[k][a], 2);
      sq[3 + a] += std::pow(std::stod(s.at(std::string(axis[a]) + "3")) - right[k][a], 2);
    }
    ++n;
  }
  const double eL = std::sqrt((sq[0] + sq[1] + sq[2]) / n), eR = std::sqrt((sq[3] + sq[4] + sq[5]) / n);
  return 0.5 * (eL + eR);
}

double Num(const std::string& s) { return std::stod(s); }

TEST(SimVsReal, OneRealRunItsErrorIsThePacksNaiveKpi1AndTheTableHasItsColumns) {
  ASSERT_TRUE(fs::exists(DataPack() / kRun / "som_state_4x4.csv"))
      << "the authors' data pack is missing (looked at " << DataPack() << "); this test did not run";
  const fs::path out = FreshDir("sim_vs_real");
  const CliResult r = RunCli("sim-vs-real " + kExperiment + " --no-plot --out '" + out.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;

  const std::string header = ReadFile(out / "report.csv").substr(0, ReadFile(out / "report.csv").find('\n'));
  EXPECT_EQ(header,
            "run,trajectory,ts_s,horizon_steps,vision_weight,real_error_m,sim_error_m,difference_m,within_1cm,"
            "real_a_mpc_m,real_b_robot_m,real_c_cloth_vision_m,real_d_bias_m,sim_a_mpc_m,sim_b_robot_m,sim_c_cloth_vision_m,"
            "sim_d_bias_m,sim_e_tracking_m,sim_f_vision_m,naive_kpi1_m_in_index,real_vision_states,sim_vision_states,window_end_s,"
            "sim_error_with_real_seen_offset_m,real_command_lag_s,sim_command_lag_s,real_error_against_reference_late_m,"
            "real_seen_lower_width_m,sim_seen_lower_width_m");
  const auto rows = ReadCsv(out / "report.csv");
  ASSERT_EQ(rows.size(), 1u);
  const auto& row = rows[0];
  EXPECT_EQ(row.at("run"), "session_2021_07_14/" + kExperiment);
  EXPECT_EQ(row.at("trajectory"), "12");
  EXPECT_EQ(row.at("horizon_steps"), "20");
  EXPECT_DOUBLE_EQ(Num(row.at("ts_s")), 0.025);
  EXPECT_DOUBLE_EQ(Num(row.at("vision_weight")), 0.1);

  // The real run's error is the pack's naive KPI1 (0.1091 m in index.csv, printed to 0.1 mm),
  // and the data pack README's recipe computed here independently gives it to rounding.
  const double real = Num(row.at("real_error_m"));
  EXPECT_NEAR(real, Num(row.at("naive_kpi1_m_in_index")), 0.5e-4);
  EXPECT_NEAR(real, 0.1091, 0.5e-4);
  EXPECT_NEAR(real, NaiveKpi1(DataPack() / kRun, DataPack() / "trajectories" / "ref_12L.csv",
                              DataPack() / "trajectories" / "ref_12R.csv", 0.025), 1e-9);
  // The simulated run: a finite error of the same kind, the difference and the 1 cm verdict consistent.
  const double sim = Num(row.at("sim_error_m")), diff = Num(row.at("difference_m"));
  EXPECT_GT(sim, 0.0);
  EXPECT_LT(sim, 0.2);
  EXPECT_NEAR(diff, sim - real, 1e-12);
  EXPECT_EQ(row.at("within_1cm"), std::abs(diff) <= 0.01 ? "yes" : "no");
  // The decomposition of both; the true corners (e), (f) only in the simulation; the same 20 s
  // window of vision states at 20 Hz on both.
  for (const char* c : {"real_a_mpc_m", "real_b_robot_m", "real_c_cloth_vision_m", "real_d_bias_m", "sim_a_mpc_m",
                        "sim_b_robot_m", "sim_c_cloth_vision_m", "sim_d_bias_m", "sim_e_tracking_m", "sim_f_vision_m"}) {
    EXPECT_GT(Num(row.at(c)), 0.0) << c;
  }
  // The simulated camera sees the lower corners about 1.6 cm in and up from the true ones (the
  // lost outline, 6 px at 1.4 m), and the vision as published trails the cloth by the real
  // meshes' 0.29 s age and the 10 Hz hold: together 2-5 cm here, less than the total.
  EXPECT_GT(Num(row.at("sim_f_vision_m")), 0.02);
  EXPECT_LT(Num(row.at("sim_f_vision_m")), 0.05);
  EXPECT_LT(Num(row.at("sim_f_vision_m")), sim);
  const int real_states = std::stoi(row.at("real_vision_states")), sim_states = std::stoi(row.at("sim_vision_states"));
  EXPECT_GT(real_states, 350);
  EXPECT_NEAR(sim_states, real_states, 0.05 * real_states);
  const json real_report = ReadJson(out / kExperiment / "real" / "report.json");
  EXPECT_TRUE(real_report["differences"]["e_tracking"].contains("unavailable"));
  EXPECT_EQ(real_report["offset_definition"].get<std::string>().rfind("per corner: vis - tcp_act", 0), 0u);
  const json sim_report = ReadJson(out / kExperiment / "sim" / "report.json");
  EXPECT_FALSE(sim_report["differences"]["e_tracking"].contains("unavailable"));
  const json c = ReadJson(out / kExperiment / "comparison.json");
  EXPECT_DOUBLE_EQ(c["real"]["tracking_error_m"].get<double>(), real);
  // The simulated vision moved by the real vision's constant offset: its report has the real
  // run's first seen offset (the report's offset of a log without y is vis - TCP; this one has y,
  // so it is checked on the first row), and its error is the table's column.
  const json moved = c["sim_with_real_seen_offset"];
  EXPECT_DOUBLE_EQ(moved["tracking_error_m"].get<double>(), Num(row.at("sim_error_with_real_seen_offset_m")));
  const auto real_log = ReadCsv(out / kExperiment / "real" / "log.csv");
  const auto moved_log = ReadCsv(out / kExperiment / "sim_seen_offset" / "log.csv");
  const auto sim_log = ReadCsv(out / kExperiment / "sim" / "log.csv");
  ASSERT_FALSE(real_log.empty());
  ASSERT_FALSE(moved_log.empty());
  const auto first_seen = [](const std::vector<std::map<std::string, std::string>>& log) {
    size_t k = 0;
    while (k < log.size() && (log[k].at("vis_xL_m") == "nan" || log[k].at("tcp_act_x_m") == "nan")) ++k;
    return k;
  };
  const size_t first_real = first_seen(real_log), first_moved = first_seen(moved_log);
  ASSERT_LT(first_real, real_log.size());
  ASSERT_LT(first_moved, moved_log.size());
  ASSERT_EQ(moved_log.size(), sim_log.size());
  for (const char* axis : {"x", "y", "z"}) {
    for (const char* corner : {"L", "R"}) {
      const std::string v = std::string("vis_") + axis + corner + "_m", p = std::string("tcp_act_") + axis + "_m";
      EXPECT_NEAR(Num(moved_log[first_moved].at(v)) - Num(moved_log[first_moved].at(p)),
                  Num(real_log[first_real].at(v)) - Num(real_log[first_real].at(p)), 1e-12) << v;
      // every later state moved by the same, the reference not at all
      EXPECT_NEAR(Num(moved_log.back().at(v)) - Num(sim_log.back().at(v)), Num(moved_log[first_moved].at(v)) - Num(sim_log[first_moved].at(v)), 1e-12) << v;
      EXPECT_EQ(moved_log.back().at(std::string("ref_") + axis + corner + "_m"), sim_log.back().at(std::string("ref_") + axis + corner + "_m"));
    }
  }
  // The real vision's offset is centimetres: moved by it, the simulated error grows towards the real.
  EXPECT_GT(Num(row.at("sim_error_with_real_seen_offset_m")), sim);
  // The real commands trail the reference by tenths of a second; the simulated ones, solved at
  // once on the deterministic clock, by less than 0.1 s.
  EXPECT_GT(Num(row.at("real_command_lag_s")), 0.2);
  EXPECT_LT(Num(row.at("sim_command_lag_s")), 0.1);
  EXPECT_DOUBLE_EQ(c["command_lag_s"]["real"].get<double>(), Num(row.at("real_command_lag_s")));
  // Against the reference as late as the real commands follow it, the real error is smaller.
  EXPECT_LT(Num(row.at("real_error_against_reference_late_m")), real);
  EXPECT_GT(Num(row.at("real_error_against_reference_late_m")), 0.0);
  EXPECT_THAT(ReadFile(out / "report.md"), ::testing::HasSubstr("Where the gap goes"));
  // The simulated camera segments as the real one did, measured on the open-loop sessions (6
  // px of the outline lost); this run has no camera_pose.csv, so the camera stays the config's.
  // At rest it sees the lower edge about as narrow as the real camera did (0.261 m; the cloth is
  // 0.30 m, 0.297 m without the lost outline).
  EXPECT_EQ(c["sim_camera"]["segmentation_erosion_px"], 6);
  EXPECT_THAT(ReadFile(out / "report.md"), ::testing::HasSubstr("Simulated camera: the real one as measured on the pack's open-loop "
                                                                "sessions, 6 px of the cloth's outline lost, meshes 0.29 s old"));
  EXPECT_THAT(ReadFile(out / "report.md"), ::testing::HasSubstr("at the run's calibrated pose on 0 of the 1 runs"));
  EXPECT_DOUBLE_EQ(c["sim_camera"]["latency_s"].get<double>(), 0.29);
  EXPECT_EQ(c["sim_camera"]["stamp"], "publish");
  EXPECT_DOUBLE_EQ(c["sim_camera"]["segmentation_wander_m"][0].get<double>(), 0.012);
  EXPECT_DOUBLE_EQ(c["sim_camera"]["segmentation_wander_correlation_s"].get<double>(), 0.12);
  EXPECT_THAT(c["sim_camera"]["pose_from"].get<std::string>(), ::testing::HasSubstr("no camera_pose.csv"));
  const double real_width = Num(row.at("real_seen_lower_width_m")), sim_width = Num(row.at("sim_seen_lower_width_m"));
  EXPECT_LT(sim_width, 0.285);
  EXPECT_NEAR(sim_width, real_width, 0.02);

  // The simulated run: the run's settings, the authors' LUT row (no parameters given), the cloth
  // of the default --cloth, on the deterministic clock.
  const json cfg = ReadJson(out / kExperiment / "run" / "config.resolved.json");
  EXPECT_EQ(cfg["reference"]["trajectory"], 12);
  EXPECT_EQ(cfg["reference"]["source"], "data_pack");
  EXPECT_DOUBLE_EQ(cfg["controller"]["ts_s"].get<double>(), 0.025);
  EXPECT_EQ(cfg["controller"]["horizon_steps"], 20);
  EXPECT_DOUBLE_EQ(cfg["observer"]["vision_weight"].get<double>(), 0.1);
  EXPECT_EQ(cfg["clock"], "deterministic");
  EXPECT_EQ(cfg["sensor"]["segmentation_erosion_px"], 6);
  EXPECT_DOUBLE_EQ(cfg["sensor"]["latency_s"].get<double>(), 0.29);
  EXPECT_EQ(cfg["sensor"]["stamp"], "publish");
  EXPECT_EQ(cfg["sensor"]["segmentation_wander_m"], json::parse("[0.012, 0.009, 0.006]"));
  EXPECT_EQ(cfg["som"]["plugin"], "model/fem_som");  // the paper's SOM, as configs/default.json has it
  EXPECT_EQ(cfg["som"]["n_rows"], 10);
  for (const char* m : {"com", "bsom"}) {
    EXPECT_EQ(cfg[m]["plugin"], "model/linear_com") << m;
    EXPECT_FALSE(cfg[m].contains("stiffness_n_per_m")) << m << ": the LUT row, not given parameters";
  }
  for (const char* f : {"report.md", "report.csv"}) EXPECT_TRUE(fs::exists(out / f)) << f;
  EXPECT_THAT(ReadFile(out / "report.md"), ::testing::HasSubstr("| session_2021_07_14/" + kExperiment + " | 12 | 25 | 20 | 0.10 |"));

  // Again: the simulation is found done and not run again; the same table.
  const auto kpis_time = fs::last_write_time(out / kExperiment / "run" / "kpis.json");
  const std::string table = ReadFile(out / "report.csv");
  const CliResult again = RunCli("sim-vs-real " + kExperiment + " --no-plot --out '" + out.string() + "'");
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_THAT(again.err, ::testing::HasSubstr(kExperiment + ": simulated before"));
  EXPECT_EQ(fs::last_write_time(out / kExperiment / "run" / "kpis.json"), kpis_time);
  EXPECT_EQ(ReadFile(out / "report.csv"), table);
  fs::remove_all(out);
}

int Lines(const std::string& s) { return static_cast<int>(std::count(s.begin(), s.end(), '\n')); }

// The real camera's settings go to the simulated Kinect only: a scheme with another sensor keeps
// its own entry (nothing of sensor/rgbd_sim's is set on it), and comparison.json says no camera
// was set.
TEST(SimVsReal, AnotherSensorKeepsItsOwnSettings) {
  ASSERT_TRUE(fs::exists(DataPack() / kRun / "som_state_4x4.csv"))
      << "the authors' data pack is missing (looked at " << DataPack() << "); this test did not run";
  const fs::path out = FreshDir("sim_vs_real_ideal");
  const CliResult r = RunCli("sim-vs-real " + kExperiment + " --no-plot --out '" + out.string() +
                             "' --set '/sensor={\"plugin\": \"sensor/ideal\"}'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json cfg = ReadJson(out / kExperiment / "run" / "config.resolved.json");
  EXPECT_EQ(cfg["sensor"]["plugin"], "sensor/ideal");
  EXPECT_FALSE(cfg["sensor"].contains("segmentation_erosion_px"));
  EXPECT_FALSE(cfg["sensor"].contains("stamp"));
  const json c = ReadJson(out / kExperiment / "comparison.json");
  EXPECT_TRUE(c["sim_camera"].is_null() || c["sim_camera"].empty()) << c["sim_camera"];
  EXPECT_THAT(ReadFile(out / "report.md"), ::testing::HasSubstr("Simulated camera: the config's /sensor as it is"));
  fs::remove_all(out);
}

// clothmpc camera-check on the pack's 2021-06-23 session: the band, the age and the wander that
// sim-vs-real gives its simulated camera, and the settings as JSON.
TEST(CameraCheck, ThePacksTrainingSessionGivesTheSimulatedCamerasSettings) {
  const fs::path session = DataPack() / "cloth_id" / "train_2021_06_23";
  ASSERT_TRUE(fs::exists(session)) << "the authors' data pack is missing (looked at " << DataPack() << "); this test did not run";
  const fs::path out = FreshDir("camera_check");
  const CliResult r = RunCli("camera-check '" + session.string() + "' --out '" + (out / "camera.json").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, ::testing::HasSubstr("median over 22 recordings: band 6.45 px; over the 22 with a TCP: age 0.289 s"));
  const json j = ReadJson(out / "camera.json");
  EXPECT_EQ(j["format"], "clothmpc-camera-check/1");
  EXPECT_EQ(j["sensor"]["segmentation_erosion_px"], 6);
  EXPECT_DOUBLE_EQ(j["sensor"]["latency_s"].get<double>(), 0.29);
  EXPECT_EQ(j["sensor"]["stamp"], "publish");
  EXPECT_EQ(j["sensor"]["segmentation_wander_m"], json::parse("[0.012, 0.009, 0.006]"));
  EXPECT_DOUBLE_EQ(j["sensor"]["segmentation_wander_correlation_s"].get<double>(), 0.12);
  EXPECT_EQ(j["recordings"].size(), 22u);
  fs::remove_all(out);
}

// Not a folder, or a folder without mesh recordings: one line, exit 2, nothing written.
TEST(CameraCheck, BadInputIsOneLineAndWritesNothing) {
  const fs::path dir = FreshDir("camera_check_bad");
  const CliResult none = RunCli("camera-check '" + (dir / "nope").string() + "' --out '" + (dir / "c.json").string() + "'");
  EXPECT_EQ(none.exit_code, 2);
  EXPECT_EQ(none.err, (dir / "nope").string() + ": not a folder; expected a session of pack mesh recordings\n");
  fs::create_directories(dir / "empty");
  const CliResult empty = RunCli("camera-check '" + (dir / "empty").string() + "' --out '" + (dir / "c.json").string() + "'");
  EXPECT_EQ(empty.exit_code, 2);
  EXPECT_EQ(Lines(empty.err), 1) << empty.err;
  const CliResult width = RunCli("camera-check '" + (dir / "empty").string() + "' --cloth-width-m 0");
  EXPECT_EQ(width.exit_code, 2);
  EXPECT_EQ(width.err, "--cloth-width-m 0: expected a number > 0\n");
  EXPECT_FALSE(fs::exists(dir / "c.json"));
  fs::remove_all(dir);
}

// A cloth that is not a cloth config: one line naming the file, exit 2, nothing written.
TEST(SimVsReal, ABadClothIsOneLineAndWritesNothing) {
  const fs::path dir = FreshDir("sim_vs_real_cloth");
  const CliResult missing = RunCli("sim-vs-real --all --cloth " + (dir / "nope.json").string() + " --out " + (dir / "out").string());
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_EQ(Lines(missing.err), 1) << missing.err;
  EXPECT_THAT(missing.err, ::testing::StartsWith((dir / "nope.json").string()));
  WriteFile(dir / "nosom.json", R"({"description": "no cloth here", "com": {"plugin": "model/linear_com"}})");
  const CliResult nosom = RunCli("sim-vs-real --all --cloth " + (dir / "nosom.json").string() + " --out " + (dir / "out").string());
  EXPECT_EQ(nosom.exit_code, 2);
  EXPECT_EQ(nosom.err, (dir / "nosom.json").string() +
                           ": /som missing; expected the simulated cloth, a model entry {\"plugin\": \"model/...\", ...} "
                           "(e.g. configs/validation/bullet_som_n10.json)\n");
  const CliResult jobs = RunCli("sim-vs-real --all -j 0 --out " + (dir / "out").string());
  EXPECT_EQ(jobs.exit_code, 2);
  EXPECT_EQ(jobs.err, "-j 0: expected an integer in [1, 256]\n");
  EXPECT_FALSE(fs::exists(dir / "out"));
  fs::remove_all(dir);
}

// An unknown run, and a cloth whose plug-in does not exist (found when the run's config is
// validated, named by the cloth's file): one line, exit 2, nothing written.
TEST(SimVsReal, AnUnknownRunOrAnUnknownClothPluginIsOneLineAndWritesNothing) {
  ASSERT_TRUE(fs::exists(DataPack() / "closed_loop" / "index.csv"))
      << "the authors' data pack is missing (looked at " << DataPack() << "); this test did not run";
  const fs::path dir = FreshDir("sim_vs_real_bad");
  const CliResult unknown = RunCli("sim-vs-real cl99_traj10 --out " + (dir / "out").string());
  EXPECT_EQ(unknown.exit_code, 2);
  EXPECT_EQ(Lines(unknown.err), 1) << unknown.err;
  EXPECT_THAT(unknown.err, ::testing::StartsWith("cl99_traj10: not a run of "));
  EXPECT_THAT(unknown.err, ::testing::HasSubstr("closed_loop/index.csv; expected one of cl8_traj10_ts20_hp25_feedback_w20, "));
  WriteFile(dir / "cloth.json", R"({"som": {"plugin": "model/no_such_cloth", "n_rows": 10}})");
  const CliResult plugin = RunCli("sim-vs-real " + kExperiment + " --cloth " + (dir / "cloth.json").string() + " --out " +
                                  (dir / "out").string());
  EXPECT_EQ(plugin.exit_code, 2);
  EXPECT_EQ(Lines(plugin.err), 1) << plugin.err;
  EXPECT_THAT(plugin.err, ::testing::StartsWith((dir / "cloth.json").string() + ": /som/plugin"));
  EXPECT_FALSE(fs::exists(dir / "out"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace clothmpc::testing
