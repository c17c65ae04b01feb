// `clothmpc replay-closed-loop` on one of the authors' real closed-loop runs (data pack): the
// project's controller and B-SOM fed the recorded vision stream, beside the recorded u_TCP.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdio>

#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "cli_runner.h"

namespace clothmpc::testing {
namespace {

namespace fs = std::filesystem;

const fs::path kRun = fs::path("closed_loop") / "session_2021_07_14" / "cl10_traj12_ts25_hp20_feedback_w10";

int Lines(const std::string& text) { return static_cast<int>(std::count(text.begin(), text.end(), '\n')); }

std::vector<std::string> Fields(const std::string& csv_line) {
  std::vector<std::string> f;
  std::stringstream ls(csv_line);
  for (std::string c; std::getline(ls, c, ',');) f.push_back(c);
  return f;
}

TEST(ReplayClosedLoop, TheControllerOnARealRunCommandsWhatTheAuthorsNodeCommanded) {
  ASSERT_TRUE(fs::exists(DataPack() / kRun / "u_tcp.csv"))
      << "the authors' data pack is missing (looked at " << DataPack() << "); this test did not run";
  const fs::path out = FreshDir("replay_cl");
  // solver/sqp: Ipopt's commands to 1e-3 relative here, 30x faster (docs/learning.md, "Learning the controller").
  const CliResult r = RunCli("replay-closed-loop '" + (DataPack() / kRun).string() +
                             "' --set /solver/plugin=solver/sqp --quiet --out '" + out.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json s = ReadJson(out / "summary.json");
  // One step per recorded command; the run's settings from index.csv.
  EXPECT_EQ(s["steps"].get<int>(), Lines(ReadFile(DataPack() / kRun / "u_tcp.csv")) - 1);
  EXPECT_EQ(s["trajectory"], 12);
  EXPECT_EQ(s["horizon_steps"], 20);
  EXPECT_DOUBLE_EQ(s["vision_weight"].get<double>(), 0.1);
  EXPECT_EQ(Lines(ReadFile(out / "steps.csv")), s["steps"].get<int>() + 1);
  // Every recorded vision state reaches the B-SOM and most pass its gates.
  EXPECT_GT(s["vision_samples"].get<int>(), 400);
  EXPECT_GT(s["feedback_accepted"].get<int>(), s["vision_samples"].get<int>() / 2);
  EXPECT_EQ(s["solver_failures"], 0);
  // The same controller on the same reference and feedback: its TCP commands follow the
  // recorded ones to a few centimetres (the authors' node solved asynchronously, so the
  // two differ by the sequence timing and the vision they saw), never by the workspace.
  EXPECT_LT(s["tcp_position_rmse_m"].get<double>(), 0.08);
  EXPECT_GT(s["tcp_position_rmse_m"].get<double>(), 0.0);
  EXPECT_LT(s["tcp_orientation_rmse_deg"].get<double>(), 5.0);
  // Planned from the commanded corners, every command keeps the rigid link (planned from the
  // B-SOM's blended corners, this run's broke it by 5.5 mm; docs/architecture.md, step 7).
  EXPECT_LT(s["max_link_error_m"].get<double>(), 1e-8);
}

// The authors' optimiser with a modelled solve time (/controller/solve_time_s): at Ts 25 ms a
// 50 ms solve takes the requests of every second step and its sequence is played from the
// step it arrives at; past the hard limit (Ts Hp / 4 = 125 ms) every solve is dropped and the
// command never leaves the arm's start.
TEST(ReplayClosedLoop, AModelledSolveTimeTakesEverySecondRequestAndDropsThosePastTheLimit) {
  ASSERT_TRUE(fs::exists(DataPack() / kRun / "u_tcp.csv"))
      << "the authors' data pack is missing (looked at " << DataPack() << "); this test did not run";
  const fs::path out = FreshDir("replay_cl_modelled");
  const std::string run = "replay-closed-loop '" + (DataPack() / kRun).string() + "' --set /solver/plugin=solver/sqp --quiet";
  const CliResult r = RunCli(run + " --set /controller/solve_time_s=0.05 --out '" + (out / "late").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json s = ReadJson(out / "late" / "summary.json");
  EXPECT_DOUBLE_EQ(s["solve_time_s"].get<double>(), 0.05);
  EXPECT_EQ(s["dropped_solves"], 0);
  std::istringstream csv(ReadFile(out / "late" / "steps.csv"));
  std::string line;
  std::getline(csv, line);
  int k = 0, solved = 0, solved_odd = 0;
  double first_x = 0;
  bool moved = false;
  for (; std::getline(csv, line); ++k) {
    const std::vector<std::string> f = Fields(line);
    const bool solved_here = f[f.size() - 2] == "1";
    solved += solved_here;
    solved_odd += solved_here && k % 2 == 1;
    const double x = std::stod(f[1]);
    if (k == 0) first_x = x;
    moved = moved || std::abs(x - first_x) > 1e-3;
  }
  EXPECT_EQ(solved, (k + 1) / 2);
  EXPECT_EQ(solved_odd, 0);
  EXPECT_TRUE(moved);
  const CliResult dropped = RunCli(run + " --set /controller/solve_time_s=0.2 --out '" + (out / "dropped").string() + "'");
  ASSERT_EQ(dropped.exit_code, 0) << dropped.err;
  const nlohmann::json d = ReadJson(out / "dropped" / "summary.json");
  EXPECT_GT(d["dropped_solves"].get<int>(), 100);
  std::istringstream held(ReadFile(out / "dropped" / "steps.csv"));
  std::getline(held, line);
  std::vector<std::string> start;
  int same = 0, rows = 0;
  while (std::getline(held, line)) {
    const std::vector<std::string> f = Fields(line);
    const std::vector<std::string> ours(f.begin() + 1, f.begin() + 4);  // ours_px, ours_py, ours_pz
    if (rows++ == 0) start = ours;
    same += ours == start;
  }
  EXPECT_GT(rows, 900);
  EXPECT_EQ(same, rows);  // every command is the arm's start
}

// A path is read as named: one that does not exist is refused, even when it ends in the
// session/run name of a pack run (it used to replay the pack's copy and exit 0).
TEST(ReplayClosedLoop, ANamedPathIsReadOrRefusedNeverReplacedByThePacksCopy) {
  const std::string named = "/tmp/nowhere/session_2021_07_14/cl8_traj10_ts20_hp25_feedback_w20";
  const CliResult r = RunCli("replay-closed-loop " + named + " --quiet --out " + FreshDir("replay_named").string() + "/out");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, named + ": no such run folder or bag; expected a closed-loop run folder (u_tcp.csv, som_state_4x4.csv), "
                           "a clothmpc run folder (config.resolved.json, kpis.json, run.bag) or a ROS 1 bag\n");
  // A folder without a run, and a file that is not a bag, are refused by their names too.
  const fs::path dir = FreshDir("replay_not_a_run");
  const CliResult folder = RunCli("replay-closed-loop " + dir.string());
  EXPECT_EQ(folder.exit_code, 2);
  EXPECT_EQ(folder.err, dir.string() + ": not a run folder; expected a closed-loop run folder (u_tcp.csv, som_state_4x4.csv), "
                                       "a clothmpc run folder (config.resolved.json, kpis.json, run.bag) or a ROS 1 bag\n");
  WriteFile(dir / "x.bag", "not a bag at all");
  const CliResult garbage = RunCli("replay-closed-loop " + (dir / "x.bag").string());
  EXPECT_EQ(garbage.exit_code, 2);
  EXPECT_THAT(garbage.err, ::testing::StartsWith((dir / "x.bag").string() + ": not a readable ROS 1 bag"));
  EXPECT_EQ(std::count(garbage.err.begin(), garbage.err.end(), '\n'), 1) << garbage.err;
  fs::remove_all(dir);
}

// A run of the pack's layout made here (3 commands, 2 vision states of a 4 x 4 mesh): outside
// the pack its settings come from --set, and a missing one is named; inside a pack whose
// index.csv row has a bad value, the error names that file and line (not --set).
void WriteTinyRun(const fs::path& dir) {
  fs::create_directories(dir);
  std::string u = "rec_ns,stamp_ns,seq,px,py,pz,qx,qy,qz,qw\n";
  for (int k = 0; k < 3; ++k) {
    const long long t = 1626262626000000000LL + 20000000LL * k;
    u += std::to_string(t + 1000) + "," + std::to_string(t) + "," + std::to_string(k) + ",0,-0.4,0.34,0.7071067811865476,0.7071067811865475,0,0\n";
  }
  WriteFile(dir / "u_tcp.csv", u);
  std::string h = "rec_ns,stamp_ns,seq,n_full";
  for (const char* a : {"x", "y", "z", "vx", "vy", "vz"}) {
    for (int k = 0; k < 16; ++k) h += std::string(",") + a + std::to_string(k);
  }
  std::string st = h + "\n";
  for (int k = 0; k < 2; ++k) {
    const long long t = 1626262626000000000LL + 20000000LL * k;
    st += std::to_string(t + 5000000) + "," + std::to_string(t) + "," + std::to_string(k) + ",4";
    for (int i = 0; i < 96; ++i) {
      const int node = i % 16, block = i / 16;
      const double v = block == 0 ? -0.15 + 0.1 * (node % 4) : block == 1 ? -0.4 : block == 2 ? -0.05 + 0.1 * (node / 4) : 0.0;
      st += "," + std::to_string(v);
    }
    st += "\n";
  }
  WriteFile(dir / "som_state_4x4.csv", st);
}

// steps.csv without its last column (compute_s, the machine's time per step).
std::string WithoutTiming(const fs::path& csv) {
  std::istringstream in(ReadFile(csv));
  std::string out;
  for (std::string line; std::getline(in, line);) out += line.substr(0, line.rfind(',')) + "\n";
  return out;
}

// The linear model with sim_lin's numbers, so that the tiny runs need no LUT (no data pack).
const std::string kLinear =
    R"({"plugin": "model/linear_com", "n_rows": 4, "stiffness_n_per_m": [-41.7998405537012, -39.1879707090799, -91.4967890838762], )"
    R"("damping_n_s_per_m": [-1.72864429464933, -1.33085664353071, -2.2554123678956], "delta_l0z_m": 0.0709542759848484})";
const std::string kModelSets = " --set '/com=" + kLinear + "' --set '/bsom=" + kLinear + "' --set /solver/plugin=solver/sqp";

TEST(ReplayClosedLoop, AForeignRunTakesItsSettingsFromSetAndNamesAMissingOne) {
  const fs::path dir = FreshDir("replay_foreign");
  WriteTinyRun(dir / "lab" / "my_run");
  const std::string run = (dir / "lab" / "my_run").string();
  const CliResult missing = RunCli("replay-closed-loop " + run + " --set /controller/ts_s=0.02 --quiet --out " + (dir / "out").string());
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_EQ(missing.err, run + ": the run records no /reference/trajectory (the reference trajectory), /controller/horizon_steps (H_p), "
                               "/observer/vision_weight (W_V); give --set /reference/trajectory=... --set /controller/horizon_steps=... "
                               "--set /observer/vision_weight=...\n");
  EXPECT_FALSE(fs::exists(dir / "out"));
  const std::string given = " --set /reference/trajectory=10 --set /controller/ts_s=0.02 --set /controller/horizon_steps=10"
                            " --set /observer/vision_weight=0.2" + kModelSets;
  const CliResult ok = RunCli("replay-closed-loop " + run + given + " --quiet --out " + (dir / "out").string());
  ASSERT_EQ(ok.exit_code, 0) << ok.err;
  const nlohmann::json s = ReadJson(dir / "out" / "summary.json");
  EXPECT_EQ(s["steps"], 3);
  EXPECT_EQ(s["vision_samples"], 2);
  EXPECT_EQ(s["horizon_steps"], 10);
  // Written as a bag, the run replays from the bag alone (the settings travel in it) to the
  // same numbers.
  const fs::path bag = dir / "elsewhere" / "my_run.bag";
  fs::create_directories(bag.parent_path());
  const CliResult w = RunCli("replay-closed-loop " + run + given + " --write-bag " + bag.string());
  ASSERT_EQ(w.exit_code, 0) << w.err;
  const CliResult b = RunCli("replay-closed-loop " + bag.string() + " --quiet --out " + (dir / "out_bag").string());
  ASSERT_EQ(b.exit_code, 0) << b.err;
  nlohmann::json from_bag = ReadJson(dir / "out_bag" / "summary.json"), from_csv = s;
  for (nlohmann::json* j : {&from_bag, &from_csv}) {
    for (const char* k : {"run", "source", "kpi2_s", "config"}) j->erase(k);
  }
  EXPECT_EQ(from_bag, from_csv);
  EXPECT_EQ(WithoutTiming(dir / "out_bag" / "steps.csv"), WithoutTiming(dir / "out" / "steps.csv"));
  // And imported (the route from a lab's own bag): the canonical recording keeps in replay/ the
  // stamps, reception times and orientations the replay needs, and the bag's settings.
  const CliResult imp = RunCli("import --rosbag " + bag.string() + " --out " + (dir / "imported").string() + " --mesh-source state_som");
  ASSERT_EQ(imp.exit_code, 0) << imp.err;
  const CliResult i = RunCli("replay-closed-loop " + (dir / "imported").string() + " --quiet --out " + (dir / "out_imported").string());
  ASSERT_EQ(i.exit_code, 0) << i.err;
  EXPECT_EQ(WithoutTiming(dir / "out_imported" / "steps.csv"), WithoutTiming(dir / "out" / "steps.csv"));
  fs::remove_all(dir);
}

// A clothmpc run recorded with /output/rosbag (the default scheme: the simulated WAM, camera and
// B-SOM) replays from its folder: the settings of its config.resolved.json, its run.bag.
TEST(ReplayClosedLoop, AClothmpcRunReplaysWithTheSettingsOfItsConfig) {
  const fs::path dir = FreshDir("replay_clothmpc_run");
  const std::string traj = std::string(CLOTHMPC_SOURCE_DIR) + "/configs/sweeps/short_traj.json";
  const CliResult run = RunCli("run configs/default.json --set /output/rosbag=true --set /reference/trajectory=" + traj +
                               " --set /controller/horizon_steps=20 --quiet --out " + (dir / "run").string());
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const CliResult r = RunCli("replay-closed-loop " + (dir / "run").string() + " --set '/bsom=" + kLinear +
                             "' --set /solver/plugin=solver/sqp --quiet --out " + (dir / "out").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json s = ReadJson(dir / "out" / "summary.json"), k = ReadJson(dir / "run" / "kpis.json");
  EXPECT_EQ(s["trajectory"], traj);
  EXPECT_EQ(s["horizon_steps"], 20);
  EXPECT_EQ(s["steps"], k["steps"]);  // one desired pose per step of the run
  EXPECT_GT(s["vision_samples"].get<int>(), 0);
  // The same controller on the same feedback: its commands follow the run's to millimetres
  // (the run's B-SOM saw the camera later than this replay's synchronous solve would).
  EXPECT_LT(s["tcp_position_rmse_m"].get<double>(), 0.01);
  fs::remove_all(dir);
}

TEST(ReplayClosedLoop, ABadValueInThePacksIndexNamesTheIndexFileAndLine) {
  const fs::path dir = FreshDir("replay_index");
  const fs::path pack = dir / "pack";
  WriteTinyRun(pack / "closed_loop" / "s1" / "e1");
  WriteFile(pack / "closed_loop" / "index.csv", "session,experiment,traj,Ts_s,Hp,W_V\ns1,e1,10,0.02,25,10\n");
  const CliResult r = RunCli("replay-closed-loop " + (pack / "closed_loop" / "s1" / "e1").string() + kModelSets + " --quiet --out " +
                                 (dir / "out").string(),
                             "CLOTHMPC_DATA=" + pack.string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, ::testing::StartsWith((pack / "closed_loop" / "index.csv").string() + ":2: /observer/vision_weight = 10; expected"));
  EXPECT_THAT(r.err, ::testing::Not(::testing::HasSubstr("--set")));
  EXPECT_FALSE(fs::exists(dir / "out"));
  fs::remove_all(dir);
}

// The Goal of the replay of any run: a pack run written out as a bag by the project's own bag
// writer and replayed from that bag alone, outside the pack's folder and with no data pack at
// all, gives that run's row of docs/recordings.md (cl8, the table's first) to the printed digit.
TEST(ReplayClosedLoop, APackRunWrittenAsABagReplaysFromTheBagAloneToItsReadmeRow) {
  const fs::path run = DataPack() / "closed_loop" / "session_2021_07_14" / "cl8_traj10_ts20_hp25_feedback_w20";
  ASSERT_TRUE(fs::exists(run / "u_tcp.csv")) << "the authors' data pack is missing (looked at " << DataPack() << ")";
  const fs::path dir = FreshDir("replay_cl8_bag");
  const fs::path bag = dir / "cl8.bag";
  const CliResult w = RunCli("replay-closed-loop '" + run.string() + "' --write-bag '" + bag.string() + "'");
  ASSERT_EQ(w.exit_code, 0) << w.err;
  fs::create_directories(dir / "empty_pack");
  const CliResult r = RunCli("replay-closed-loop '" + bag.string() + "' --quiet --out '" + (dir / "out").string() + "'",
                             "CLOTHMPC_DATA=" + (dir / "empty_pack").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json s = ReadJson(dir / "out" / "summary.json");
  auto f = [](double v, const char* fmt) {
    char b[32];
    std::snprintf(b, sizeof b, fmt, v);
    return std::string(b);
  };
  // docs/recordings.md "Replay of the real closed-loop runs": | ... | 1413 | 32.5 | 102.9 | 0.48 | 19.0 | 1.02 | 73.5 | 375 / 566 |
  const std::string row = std::to_string(s["steps"].get<int>()) + " | " + f(1e3 * s["tcp_position_rmse_m"].get<double>(), "%.1f") +
                          " | " + f(1e3 * s["tcp_position_max_m"].get<double>(), "%.1f") + " | " + f(s["best_lag_s"].get<double>(), "%.2f") +
                          " | " + f(1e3 * s["tcp_position_rmse_at_best_lag_m"].get<double>(), "%.1f") + " | " +
                          f(s["tcp_orientation_rmse_deg"].get<double>(), "%.2f") + " | " +
                          f(1e3 * s["estimate_vs_vision_rmse_m"].get<double>(), "%.1f") + " | " +
                          std::to_string(s["feedback_accepted"].get<int>()) + " / " + std::to_string(s["vision_samples"].get<int>());
  EXPECT_EQ(row, "1413 | 32.5 | 102.9 | 0.48 | 19.0 | 1.02 | 73.5 | 375 / 566");
  EXPECT_EQ(s["trajectory"], 10);
  EXPECT_EQ(s["horizon_steps"], 25);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace clothmpc::testing
