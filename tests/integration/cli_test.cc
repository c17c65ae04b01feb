// The clothmpc CLI end to end: plug-in listing, broken plug-ins, every bad-config class with
// its pinned one-line message and exit 2 (and nothing written), a default run and its files,
// determinism, and the real-time fallback with a deliberately late solver.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <set>
#include <sstream>

#include "cli_runner.h"

namespace clothmpc::testing {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

// Reads log.csv into column-name -> values.
std::map<std::string, std::vector<double>> ReadLog(const fs::path& p) {
  std::istringstream in(ReadFile(p));
  std::string line;
  std::getline(in, line);
  std::vector<std::string> names;
  std::stringstream hs(line);
  for (std::string f; std::getline(hs, f, ',');) names.push_back(f);
  std::map<std::string, std::vector<double>> cols;
  while (std::getline(in, line)) {
    std::stringstream ls(line);
    size_t i = 0;
    for (std::string f; std::getline(ls, f, ','); ++i) cols[names.at(i)].push_back(std::stod(f));
  }
  return cols;
}

TEST(Cli, PluginsListsEveryBuiltPluginWithItsKind) {
  const CliResult r = RunCli("plugins --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json list = nlohmann::json::parse(r.out);
  std::set<std::string> names;
  for (const auto& p : list) {
    names.insert(p["name"].get<std::string>());
    EXPECT_EQ(p["name"].get<std::string>().rfind(p["kind"].get<std::string>() + "/", 0), 0u);
    EXPECT_EQ(p["abi"], "1.4");
  }
  for (const char* expected : {"model/linear_com", "model/fem_som", "model/bullet_som", "solver/ipopt",
                               "solver/nlopt", "solver/sqp", "observer/none", "robot/ideal",
                               "sensor/ideal"}) {
    EXPECT_TRUE(names.count(expected)) << expected << " missing from `clothmpc plugins`";
  }
  const CliResult table = RunCli("plugins");
  EXPECT_THAT(table.out, HasSubstr("solver    solver/ipopt"));
}

TEST(Cli, DescribeShowsParametersWithDefaultsAndUnits) {
  const CliResult r = RunCli("plugins --describe sensor/ideal");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("/latency_s  a number >= 0 [s]; default 0"));
  const CliResult bad = RunCli("plugins --describe solver/ipopot");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_THAT(bad.err, HasSubstr("\"solver/ipopot\" is not a known plug-in; known solvers: "));
}

TEST(Cli, BrokenPluginFilesAreRejectedWithExit2) {
  const std::string file = std::string(CLOTHMPC_BAD_PLUGIN_DIR) + "/libclothmpc_fixture_wrong_abi.so";
  const CliResult r = RunCli("plugins --load " + file);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "plugin " + file + ": ABI 2.0, host speaks 1.x; rebuild it against clothmpc SDK 1.\n");
  const CliResult scan = RunCli("plugins", std::string("CLOTHMPC_PLUGIN_PATH=") + CLOTHMPC_BAD_PLUGIN_DIR);
  EXPECT_EQ(scan.exit_code, 2);
  EXPECT_THAT(scan.err, HasSubstr("libclothmpc_fixture_missing_symbol.so: no symbol clothmpc_plugin_entry"));
  EXPECT_THAT(scan.out, HasSubstr("solver/throws_on_create"));
}

TEST(Cli, PluginThatThrowsOnCreateIsAnInputError) {
  const fs::path dir = FreshDir("throws");
  WriteFile(dir / "c.json", std::string(R"({"extends": ")") + CLOTHMPC_SOURCE_DIR +
                                "/configs/sim_lin.json\", \"plugin_path\": [\"" +
                                CLOTHMPC_BAD_PLUGIN_DIR +
                                "\"], \"solver\": {\"plugin\": \"solver/throws_on_create\"}}");
  const CliResult r = RunCli("run " + (dir / "c.json").string() + " --out " + (dir / "out").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("c.json: /solver/plugin = \"solver/throws_on_create\"; "
                               "solver/throws_on_create failed to create: licence server unreachable"));
  EXPECT_FALSE(fs::exists(dir / "out"));
}

// Each class of bad config: the config text (extending the default), the expected stderr.
struct BadConfig {
  std::string name;
  std::string body;      // keys after "extends"
  std::string expected;  // exact stderr after the file name prefix
};

class BadConfigs : public ::testing::TestWithParam<BadConfig> {};

TEST_P(BadConfigs, OneLineExit2AndNothingWritten) {
  const BadConfig& c = GetParam();
  const fs::path dir = FreshDir("bad_" + c.name);
  const fs::path cfg = dir / "bad.json";
  WriteFile(cfg, std::string(R"({"extends": ")") + CLOTHMPC_SOURCE_DIR + "/configs/sim_lin.json\"" +
                     (c.body.empty() ? "" : ", " + c.body) + "}");
  const fs::path out = dir / "out";
  const CliResult r = RunCli("run " + cfg.string() + " --out " + out.string());
  EXPECT_EQ(r.exit_code, 2) << r.err;
  // The missing-file message ends with the resolved path, which holds the test's pid.
  if (c.name == "missing_file") {
    EXPECT_EQ(r.err.rfind(cfg.string() + ": " + c.expected, 0), 0u) << r.err;
    EXPECT_THAT(r.err, HasSubstr("bad_missing_file/no_such_traj.json)\n"));
  } else {
    EXPECT_EQ(r.err, cfg.string() + ": " + c.expected + "\n");
  }
  EXPECT_FALSE(fs::exists(out)) << "a rejected config must not create its run folder";
  const CliResult v = RunCli("validate " + cfg.string());
  EXPECT_EQ(v.exit_code, 2);
}

INSTANTIATE_TEST_SUITE_P(
    EveryClass, BadConfigs,
    ::testing::Values(
        BadConfig{"unknown_key", R"("controller": {"horizon": 20})",
                  "/controller/horizon = 20; unknown key (did you mean \"horizon_steps\"?); allowed keys: "
                  "adaptive_q, horizon_steps, kappa, link_tolerance_m2, max_step_m, parametrisation, "
                  "penalty, q, r, rigid_link, solve_time_s, state_bounds, tcp_offset_m, time_align_sequences, timeout_s, ts_s, warm_start, workspace"},
        BadConfig{"wrong_type", R"("controller": {"horizon_steps": "25"})",
                  "/controller/horizon_steps = \"25\"; expected an integer in [1, 500]"},
        BadConfig{"out_of_range", R"("controller": {"horizon_steps": 0})",
                  "/controller/horizon_steps = 0; expected an integer in [1, 500]"},
        BadConfig{"wrong_units", R"("controller": {"ts_s": 20})",
                  "/controller/ts_s = 20; expected a number in [0.001, 1] [s]"},
        BadConfig{"bad_enum", R"("clock": "fast")",
                  "/clock = \"fast\"; expected one of \"deterministic\", \"wall\""},
        BadConfig{"unknown_plugin", R"("solver": {"plugin": "solver/ipopot"})",
                  "/solver/plugin = \"solver/ipopot\" is not a known plug-in; known solvers: "
                  "solver/ipopt, solver/nlopt, solver/sqp."},
        BadConfig{"plugin_key", R"("solver": {"plugin": "solver/ipopt", "tolerance": 1})",
                  "/solver/tolerance = 1; unknown key (did you mean \"tol\"?); allowed keys: "
                  "hessian_approximation, max_iter, options, print_level, tol, warm_start"},
        BadConfig{"missing_file", R"("reference": {"trajectory": "no_such_traj.json"})",
                  "/reference/trajectory = \"no_such_traj.json\"; no such file (resolved to /tmp/"}));

TEST(Cli, InvalidJsonAndCyclesAndMissingConfig) {
  const fs::path dir = FreshDir("json");
  WriteFile(dir / "broken.json", "{\n  \"seed\": 1,\n  oops\n}\n");
  CliResult r = RunCli("run " + (dir / "broken.json").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr((dir / "broken.json").string() + ":3:3: invalid JSON"));
  WriteFile(dir / "a.json", R"({"extends": "b.json"})");
  WriteFile(dir / "b.json", R"({"extends": "a.json"})");
  r = RunCli("run " + (dir / "a.json").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("cyclic extends chain"));
  r = RunCli("run " + (dir / "none.json").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, (dir / "none.json").string() + ": no such file\n");
  r = RunCli("run " + dir.string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("is a directory"));
  r = RunCli("run configs/sim_lin.json --set /controller/horizon_steps=-1");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "--set: /controller/horizon_steps = -1; expected an integer in [1, 500]\n");
}

TEST(Cli, DefaultRunWritesItsFilesAndHoldsEveryConstraint) {
  const fs::path out = FreshDir("default") / "run";
  const CliResult r = RunCli("run configs/sim_lin.json --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("KPI1 "));
  const nlohmann::json k = ReadJson(out / "kpis.json");
  for (const char* key : {"kpi1_m", "kpi2_s", "kpi2_max_s", "steps", "timeouts", "fallback_steps",
                          "max_link_error_m", "max_step_m"}) {
    EXPECT_TRUE(k.contains(key)) << key;
  }
  EXPECT_EQ(k["steps"], 699);
  EXPECT_EQ(k["timeouts"], 0);
  EXPECT_EQ(k["fallback_steps"], 0);
  const nlohmann::json resolved = ReadJson(out / "config.resolved.json");
  EXPECT_EQ(resolved["controller"]["tcp_offset_m"], 0.09);  // defaults are filled
  const auto log = ReadLog(out / "log.csv");
  ASSERT_EQ(log.at("step").size(), 699u);
  // Constraints on every logged step: the rigid link (Ipopt's tolerance: well below 1 µm) and
  // the box on each local displacement (exact up to round-off).
  for (double e : log.at("link_error_m")) EXPECT_LT(e, 1e-6);
  for (const char* c : {"xL", "xR", "yL", "yR", "zL", "zR"}) {
    for (double u : log.at(std::string("u_local_") + c + "_m")) EXPECT_LE(std::abs(u), 0.05 + 1e-12);
  }
}

TEST(Cli, DeterministicRunsAreIdentical) {
  const fs::path d = FreshDir("determinism");
  ASSERT_EQ(RunCli("run configs/sim_lin.json -q --out " + (d / "a").string()).exit_code, 0);
  ASSERT_EQ(RunCli("run configs/sim_lin.json -q --out " + (d / "b").string()).exit_code, 0);
  auto a = ReadLog(d / "a" / "log.csv"), b = ReadLog(d / "b" / "log.csv");
  a.erase("compute_s");  // wall time of each solve: the only column allowed to differ
  b.erase("compute_s");
  EXPECT_TRUE(a == b);
}

// The real-time scheme with a solver that is late on purpose (Ts 20 ms, hard limit
// Ts Hp / 4 = 125 ms): the loop keeps playing the last sequence, the inputs stay within the
// per-step bound and continuous, and a solve past the limit is dropped and counted.
std::string WallConfig(const fs::path& dir, double sleep_s) {
  WriteFile(dir / "short.json", R"({"format": "clothmpc-trajectory/1",
    "start": {"left_m": [-0.15, -0.4, -0.05], "right_m": [0.15, -0.4, -0.05]},
    "segments": [{"hold": 5}, {"move_m": [0.0, -0.03, 0.03], "steps": 40}, {"hold": 10}]})");
  WriteFile(dir / "wall.json", std::string(R"({"extends": ")") + CLOTHMPC_SOURCE_DIR +
                                   "/configs/sim_lin.json\", \"clock\": \"wall\", \"plugin_path\": [\"" +
                                   CLOTHMPC_TEST_PLUGIN_DIR + "\"], \"reference\": {\"trajectory\": \"short.json\"}," +
                                   "\"solver\": {\"plugin\": \"solver/sleepy\", \"sleep_s\": " +
                                   std::to_string(sleep_s) + "}}");
  return (dir / "wall.json").string();
}

TEST(Cli, LateSolverFallsBackOnTheLastSequence) {
  const fs::path dir = FreshDir("late");
  const CliResult r = RunCli("run " + WallConfig(dir, 0.06) + " -q --out " + (dir / "out").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json k = ReadJson(dir / "out" / "kpis.json");
  EXPECT_EQ(k["timeouts"], 0);              // 60 ms < the 125 ms hard limit
  EXPECT_GT(k["fallback_steps"], 20);       // ~2 of every 3 steps play an older sequence
  EXPECT_LE(k["max_step_m"].get<double>(), 0.05 + 1e-12);
  const auto log = ReadLog(dir / "out" / "log.csv");
  // Playing on: the fallback steps use later elements of the same sequence.
  int replayed = 0;
  for (size_t i = 0; i < log.at("step").size(); ++i) {
    if (log.at("fallback")[i] == 1 && log.at("sequence_index")[i] > 0) ++replayed;
  }
  EXPECT_GT(replayed, 10);
  // Continuity: no corner jumps by more than the per-step bound (per axis, plus round-off).
  for (const char* c : {"xL", "xR", "yL", "yR", "zL", "zR"}) {
    const std::vector<double>& cmd = log.at(std::string("cmd_") + c + "_m");
    for (size_t i = 1; i < cmd.size(); ++i) EXPECT_LE(std::abs(cmd[i] - cmd[i - 1]), 0.05 * std::sqrt(3.0) + 1e-9);
  }
}

TEST(Cli, SolvesPastTheHardLimitAreDroppedAndTheRobotHolds) {
  const fs::path dir = FreshDir("timeout");
  const CliResult r = RunCli("run " + WallConfig(dir, 0.3) + " -q --out " + (dir / "out").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json k = ReadJson(dir / "out" / "kpis.json");
  EXPECT_GT(k["timeouts"], 0);
  EXPECT_EQ(k["fallback_steps"], k["steps"]);  // no sequence ever arrived
  EXPECT_EQ(k["max_step_m"], 0.0);             // so the corners held still
}

// The same scheme on the deterministic clock with a modelled solve time (/controller/solve_time_s):
// every solve takes 50 ms of the robot's computer (2.5 steps at Ts 20 ms), so a sequence made
// at step k is played from step k + 3, the optimiser takes the requests of steps 0, 3, 6, ...,
// and the run is reproducible. Past the hard limit every solve is dropped.
TEST(Cli, AModelledSolveTimePlaysEachSequenceLateAndReproducibly) {
  const fs::path dir = FreshDir("modelled");
  WriteFile(dir / "short.json", R"({"format": "clothmpc-trajectory/1",
    "start": {"left_m": [-0.15, -0.4, -0.05], "right_m": [0.15, -0.4, -0.05]},
    "segments": [{"hold": 5}, {"move_m": [0.0, -0.03, 0.03], "steps": 40}, {"hold": 10}]})");
  WriteFile(dir / "modelled.json", std::string(R"({"extends": ")") + CLOTHMPC_SOURCE_DIR +
                                       "/configs/sim_lin.json\", \"reference\": {\"trajectory\": \"short.json\"}}");
  const std::string config = (dir / "modelled.json").string();
  for (const char* out : {"a", "b"}) {
    const CliResult r = RunCli("run " + config + " --set /controller/solve_time_s=0.05 -q --out " + (dir / out).string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  const nlohmann::json k = ReadJson(dir / "a" / "kpis.json");
  const int steps = k["steps"].get<int>();
  EXPECT_EQ(k["timeouts"], 0);
  EXPECT_EQ(k["solves"].get<int>(), (steps - 1) / 3);  // the last one still running at the end
  const auto log = ReadLog(dir / "a" / "log.csv");
  for (size_t i = 0; i < log.at("step").size(); ++i) {
    const int step = static_cast<int>(log.at("step")[i]);
    if (step < 3) {
      EXPECT_EQ(log.at("sequence_id")[i], -1) << step;  // nothing has arrived yet: the start is held
      continue;
    }
    // The sequence made at the last multiple of 3 before this step, from its first element.
    EXPECT_EQ(log.at("fallback")[i], step % 3 == 0 ? 0 : 1) << step;
    EXPECT_EQ(log.at("sequence_index")[i], step % 3) << step;
  }
  auto a = ReadLog(dir / "a" / "log.csv"), b = ReadLog(dir / "b" / "log.csv");
  a.erase("compute_s");
  b.erase("compute_s");
  EXPECT_TRUE(a == b);
  // Past the hard limit (Ts Hp / 4 = 125 ms) nothing ever arrives and the corners hold.
  const CliResult late = RunCli("run " + config + " --set /controller/solve_time_s=0.2 -q --out " + (dir / "late").string());
  ASSERT_EQ(late.exit_code, 0) << late.err;
  const nlohmann::json kl = ReadJson(dir / "late" / "kpis.json");
  EXPECT_GT(kl["timeouts"], 0);
  EXPECT_EQ(kl["timeouts"], kl["solves"]);
  EXPECT_EQ(kl["fallback_steps"], kl["steps"]);
  EXPECT_EQ(kl["max_step_m"], 0.0);
  // A modelled solve time on the wall clock is a second clock: refused, nothing written.
  const CliResult wall = RunCli("run " + config + " --set /controller/solve_time_s=0.05 --set /clock=wall -q --out " +
                                (dir / "wall").string());
  EXPECT_EQ(wall.exit_code, 2);
  EXPECT_THAT(wall.err, ::testing::HasSubstr("/controller/solve_time_s"));
  EXPECT_FALSE(fs::exists(dir / "wall"));
}

TEST(Cli, ImportAndReplayARealRecording) {
  const fs::path mesh = DataPack() / "cloth_id" / "train_2021_06_23" / "n4_traj8_1_mesh.csv";
  ASSERT_TRUE(fs::exists(mesh)) << "the authors' data pack is missing (looked at " << DataPack() << ")";
  const fs::path d = FreshDir("import");
  CliResult r = RunCli("import " + mesh.string() + " --out " + (d / "rec").string() + " --ts 0.01");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(d / "rec" / "meta.json"));
  WriteFile(d / "m.json", R"({"som": {"plugin": "model/linear_com", "n_rows": 4, "local_frame": false,
    "stiffness_n_per_m": [-274.747294335556, -166.119775584399, -449.759628676822],
    "damping_n_s_per_m": [-4.31674533450308, -3.75355665824581, -5.17736138187628],
    "delta_l0z_m": 0.0127994627533413}})");
  r = RunCli("replay " + (d / "m.json").string() + " --recording " + (d / "rec").string() + " --out " + (d / "out").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = ReadJson(d / "out" / "replay.json");
  // LearntMdl_Data.csv, set 10, traj 8 trial 1, 10 ms: the authors' reward -21.6083 cm².
  EXPECT_NEAR(j["reward_cm2"].get<double>(), -21.6083, 0.05 * 21.6083);
  EXPECT_TRUE(fs::exists(d / "out" / "node_error.csv"));
  // Bad input: exit 2 and nothing written.
  r = RunCli("import " + (d / "nope.csv").string() + " --out " + (d / "bad").string() + " --ts 0.01");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_FALSE(fs::exists(d / "bad"));
  r = RunCli("import " + mesh.string() + " --out " + (d / "bad").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "trimming needs a uniform step: give --ts S, or --no-trim\n");
}

// A pack mesh CSV of a 4 x 4 cloth in the vision node's order (column by column from the
// top-left of the image, as the reorder rule expects), camera frame, frames 0.1 s apart: the
// whole cloth moves along camera x at `speed_m_s`; `spike` lifts node 5 of frame 10 by 10 cm.
std::string PackMesh(int frames, double speed_m_s, bool spike = false) {
  std::ostringstream s;
  s.precision(9);
  s << "rec_ns,stamp_ns,seq,n";
  for (const char* a : {"x", "y", "z"}) {
    for (int k = 0; k < 16; ++k) s << "," << a << k;
  }
  s << "\n";
  for (int t = 0; t < frames; ++t) {
    const long long stamp = 1622100000000000000LL + 100000000LL * t;
    s << stamp + 5000000 << "," << stamp << "," << t << ",4";
    for (int k = 0; k < 16; ++k) s << "," << 0.09 * (k / 4) + speed_m_s * 0.1 * t;  // x: image column
    for (int k = 0; k < 16; ++k) s << "," << 0.09 * (k % 4);                          // y: down the image
    for (int k = 0; k < 16; ++k) s << "," << 1.2 + (spike && t == 10 && k == 5 ? 0.1 : 0.0);  // depth
    s << "\n";
  }
  return s.str();
}

const char* kCampose = "rec_ns,px,py,pz,qx,qy,qz,qw\n1,0,0,0,0,0,0,1\n";

std::set<std::string> Entries(const fs::path& dir) {
  std::set<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.insert(e.path().filename().string());
  return names;
}

TEST(Cli, ImportTakesASessionsMeshRecordingsByContentWhateverTheirNames) {
  const fs::path d = FreshDir("import_by_content");
  const fs::path session = d / "session";
  fs::create_directories(session);
  WriteFile(session / "take_A.csv", PackMesh(30, 0.05));
  WriteFile(session / "take_B_mesh.csv", PackMesh(25, 0.05));
  WriteFile(session / "take_A_tcp.csv", "rec_ns,stamp_ns,seq,px,py,pz,qx,qy,qz,qw\n1,2,0,0.1,-0.4,0.3,0,0,0,1\n");
  WriteFile(session / "n4_calibration_campose.csv", kCampose);
  WriteFile(session / "notes.txt", "");
  const CliResult r = RunCli("import '" + session.string() + "' --out '" + (d / "out").string() + "' --ts 0.05");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // Both mesh files, named by their stem without _mesh; nothing for the others.
  EXPECT_EQ(Entries(d / "out"), (std::set<std::string>{"take_A", "take_B"}));
  const nlohmann::json meta = ReadJson(d / "out" / "take_A" / "meta.json");
  EXPECT_EQ(meta["n_rows"], 4);
  EXPECT_EQ(meta["camera_pose_file"], (session / "n4_calibration_campose.csv").string());
  // The skipped files, each with why, in one line.
  EXPECT_EQ(r.err, "clothmpc import: " + session.string() + ": skipped 3 files that are not pack mesh recordings: "
                   "n4_calibration_campose.csv (columns rec_ns,px,py,pz,...), notes.txt (empty), "
                   "take_A_tcp.csv (columns rec_ns,stamp_ns,seq,px,...)\n");
  EXPECT_THAT(r.out, HasSubstr((d / "out" / "take_B").string() + ": "));

  // A damaged file with the mesh header is an error (file:line), not a skipped file, and the
  // import writes nothing.
  std::string corrupt = PackMesh(5, 0.05);
  corrupt.insert(corrupt.find('\n', corrupt.find('\n') + 1) + 1, "1,2,3,4,0.5\n");
  WriteFile(session / "take_C.csv", corrupt);
  const CliResult bad = RunCli("import '" + session.string() + "' --out '" + (d / "bad").string() + "' --ts 0.05");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_EQ(bad.err, (session / "take_C.csv").string() + ":3: 5 columns, expected 52 (4 + 16 nodes x 3)\n");
  EXPECT_FALSE(fs::exists(d / "bad"));

  // Two files that would land in one folder.
  fs::remove(session / "take_C.csv");
  WriteFile(session / "take_A_mesh.csv", PackMesh(30, 0.05));
  const CliResult twice = RunCli("import '" + session.string() + "' --out '" + (d / "twice").string() + "' --ts 0.05");
  EXPECT_EQ(twice.exit_code, 2);
  EXPECT_EQ(twice.err, session.string() + ": take_A.csv and take_A_mesh.csv would both be imported into " +
                           (d / "twice" / "take_A").string() + "; rename one\n");
  EXPECT_FALSE(fs::exists(d / "twice"));
}

TEST(Cli, ImportWithoutACameraPoseOrMeshRecordingsSaysSoAndWritesNothing) {
  const fs::path d = FreshDir("import_no_campose");
  const fs::path session = d / "session";
  fs::create_directories(session);
  WriteFile(session / "take_A.csv", PackMesh(30, 0.05));
  WriteFile(session / "calib.csv", kCampose);  // not the pack's calibration name
  const CliResult r = RunCli("import '" + session.string() + "' --out '" + (d / "out").string() + "' --ts 0.05");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, (session / "take_A.csv").string() + ": no camera pose for this 4x4 mesh recording: " +
                       (session / "n4_calibration_campose.csv").string() + " does not exist (the pack keeps one calibration "
                       "per mesh size, n<n>_calibration_campose.csv, beside its recordings); give the camera pose with --campose FILE\n");
  EXPECT_FALSE(fs::exists(d / "out"));
  const CliResult given = RunCli("import '" + session.string() + "' --campose '" + (session / "calib.csv").string() +
                                 "' --out '" + (d / "out").string() + "' --ts 0.05");
  ASSERT_EQ(given.exit_code, 0) << given.err;
  EXPECT_EQ(Entries(d / "out"), (std::set<std::string>{"take_A"}));

  // A folder without mesh recordings: one line, exit 2.
  const fs::path none = d / "none";
  fs::create_directories(none);
  WriteFile(none / "take_A_tcp.csv", "rec_ns,stamp_ns,seq,px,py,pz,qx,qy,qz,qw\n1,2,0,0.1,-0.4,0.3,0,0,0,1\n");
  const CliResult empty = RunCli("import '" + none.string() + "' --out '" + (d / "none_out").string() + "' --ts 0.05");
  EXPECT_EQ(empty.exit_code, 2);
  EXPECT_EQ(empty.err, none.string() + ": no pack mesh recordings in this folder (a mesh recording's first line is "
                       "rec_ns,stamp_ns,seq,n,x0,..,y0,..,z0,..); skipped 1 file that is not a pack mesh recording: "
                       "take_A_tcp.csv (columns rec_ns,stamp_ns,seq,px,...)\n");
  EXPECT_FALSE(fs::exists(d / "none_out"));
}

// --with-tcp: the measured TCP beside each mesh into tcp.csv; a mesh without one is one line,
// exit 2, nothing written.
TEST(Cli, ImportWithTcpTakesTheMeasuredTcpOrSaysItIsMissing) {
  const fs::path d = FreshDir("import_with_tcp");
  const fs::path session = d / "session";
  fs::create_directories(session);
  WriteFile(session / "n4_traj8_1_mesh.csv", PackMesh(30, 0.05));
  WriteFile(session / "n4_calibration_campose.csv", kCampose);
  const CliResult missing = RunCli("import '" + session.string() + "' --out '" + (d / "out").string() + "' --no-trim --with-tcp");
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_EQ(missing.err, (session / "n4_traj8_1_mesh.csv").string() +
                             ": --with-tcp: no n4_traj8_1_tcp.csv beside it (the pack's measured TCP; the validation session has none)\n");
  EXPECT_FALSE(fs::exists(d / "out"));
  // The mesh's stamps: PackMesh's (read back from the file).
  const std::string mesh = ReadFile(session / "n4_traj8_1_mesh.csv");
  const std::string row1 = mesh.substr(mesh.find('\n') + 1);
  const long long t0 = std::stoll(row1.substr(row1.find(',') + 1));
  std::string tcp = "rec_ns,stamp_ns,seq,px,py,pz,qx,qy,qz,qw\n";
  for (int k = -2; k < 62; ++k) {
    const long long st = t0 + k * 50000000LL;
    tcp += std::to_string(st) + "," + std::to_string(st) + "," + std::to_string(k + 2) + ",0.1,-0.4,0.3,0,0,0,1\n";
  }
  WriteFile(session / "n4_traj8_1_tcp.csv", tcp);
  const CliResult ok = RunCli("import '" + session.string() + "' --out '" + (d / "out").string() + "' --no-trim --with-tcp");
  ASSERT_EQ(ok.exit_code, 0) << ok.err;
  EXPECT_TRUE(fs::exists(d / "out" / "n4_traj8_1" / "tcp.csv"));
  EXPECT_THAT(ReadFile(d / "out" / "n4_traj8_1" / "meta.json"), ::testing::HasSubstr("n4_traj8_1_tcp.csv"));
  const CliResult replay = RunCli("replay configs/validation/fem_som_n4.json --recording '" + (d / "out" / "n4_traj8_1").string() +
                                  "' --drive tcp --no-horizon --out '" + (d / "replay").string() + "'");
  EXPECT_EQ(replay.exit_code, 0) << replay.err;
}

TEST(Cli, ImportOutlierStepSaysHowMuchItReplaced) {
  const fs::path d = FreshDir("import_outliers");
  WriteFile(d / "n4_calibration_campose.csv", kCampose);
  // One spike on a slow motion (5 mm per frame): one node sample of 28 x 16 replaced.
  WriteFile(d / "slow.csv", PackMesh(30, 0.05, true));
  CliResult r = RunCli("import '" + (d / "slow.csv").string() + "' --out '" + (d / "slow").string() + "' --ts 0.05 --outliers");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, (d / "slow").string() + ": outliers: replaced 1 of 448 node samples (0.2 %) that moved >= 4 cm from the previous frame\n");
  const nlohmann::json meta = ReadJson(d / "slow" / "meta.json");
  nlohmann::json step;
  for (const nlohmann::json& s : meta["processing"]) {
    if (s["step"] == "outliers") step = s;
  }
  EXPECT_EQ(step["replaced"], 1);
  EXPECT_EQ(step["total"], 448);
  EXPECT_DOUBLE_EQ(step["fraction"].get<double>(), 1.0 / 448);
  // A fast motion (5 cm per frame, above the 4 cm threshold): every sample is "an outlier".
  WriteFile(d / "fast.csv", PackMesh(30, 0.5));
  r = RunCli("import '" + (d / "fast.csv").string() + "' --out '" + (d / "fast").string() + "' --ts 0.05 --outliers");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, (d / "fast").string() + ": outliers: replaced 448 of 448 node samples (100.0 %) that moved >= 4 cm from "
                   "the previous frame; more than 5 % is more than outliers: 4 cm between frames is less than a fast motion "
                   "moves in one frame, so real motion was replaced; import without --outliers\n");
  // Without --outliers nothing is said.
  r = RunCli("import '" + (d / "fast.csv").string() + "' --out '" + (d / "plain").string() + "' --ts 0.05");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");
}

TEST(Cli, ImportThePackSessionsFindsItsElevenRecordingsAndSkipsTheCalibration) {
  const fs::path session = DataPack() / "cloth_id" / "valid_2021_05_27";
  ASSERT_TRUE(fs::exists(session)) << "the authors' data pack is missing (looked at " << DataPack() << ")";
  const fs::path d = FreshDir("import_pack_session");
  const CliResult r = RunCli("import '" + session.string() + "' --out '" + (d / "out").string() + "' --ts 0.015");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::set<std::string> got = Entries(d / "out");
  EXPECT_EQ(got.size(), 11u);
  EXPECT_TRUE(got.count("n10_traj8_1") && got.count("n10_traj13_1"));
  EXPECT_EQ(r.err, "clothmpc import: " + session.string() + ": skipped 2 files that are not pack mesh recordings: "
                   "n10_calibration_campose.csv (columns rec_ns,px,py,pz,...), n10_calibration_joints.csv (columns rec_ns,stamp_ns,seq,q1,...)\n");
  EXPECT_EQ(ReadJson(d / "out" / "n10_traj8_1" / "meta.json")["camera_pose_file"],
            (session / "n10_calibration_campose.csv").string());
}

// The version is the one of project(VERSION) in the top-level CMakeLists.txt, never a copy.
TEST(Cli, VersionIsTheProjectVersion) {
  const std::string cmake = ReadFile(fs::path(CLOTHMPC_SOURCE_DIR) / "CMakeLists.txt");
  const std::string key = "project(clothmpc VERSION ";
  const size_t at = cmake.find(key);
  ASSERT_NE(at, std::string::npos);
  const std::string version = cmake.substr(at + key.size(), cmake.find(' ', at + key.size()) - at - key.size());
  const CliResult r = RunCli("--version");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_EQ(r.out.rfind("clothmpc " + version + " (plug-in ABI ", 0), 0u) << r.out;
}

// Every command and form prints its complete reference, and refuses a flag it does not take
// (exit 2, one line naming the flag, nothing written).
TEST(Cli, EveryCommandHasItsHelpAndRefusesAForeignFlag) {
  const std::vector<std::string> commands = {"run", "validate", "plugins", "import", "import --rosbag",
                                             "import --closed-loop", "replay", "synth", "diagnose", "report",
                                             "replay-closed-loop", "sim-vs-real", "learn model", "learn controller",
                                             "sweep", "plot", "schema"};
  const fs::path dir = FreshDir("cli_foreign_flag");
  for (const std::string& c : commands) {
    const std::string name = c.rfind("import --", 0) == 0 ? "import" : c;
    const CliResult help = RunCli(c + " --help");
    EXPECT_EQ(help.exit_code, 0) << c;
    EXPECT_EQ(help.out.rfind("usage: clothmpc " + name, 0), 0u) << c << "\n" << help.out;
    EXPECT_THAT(help.out, HasSubstr("\noptions:\n")) << c;
    EXPECT_THAT(help.out, HasSubstr("  -h, --help")) << c;
    const std::string flag = "--no-such-flag";
    const CliResult r = RunCliIn(dir, c + (c.rfind("import --", 0) == 0 ? " x" : "") + " " + flag + " --out o");
    EXPECT_EQ(r.exit_code, 2) << c << "\n" << r.err;
    EXPECT_THAT(r.err, HasSubstr("unknown option " + flag + ";")) << c;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_TRUE(fs::is_empty(dir)) << c;
  }
  // The help of the bag import lists its own flags, not the pack import's.
  const CliResult bag = RunCli("import --rosbag --help");
  EXPECT_THAT(bag.out, HasSubstr("  --mesh-source S"));
  EXPECT_THAT(bag.out, ::testing::Not(HasSubstr("--no-reorder")));
  EXPECT_THAT(RunCli("learn --help").out, HasSubstr("usage: clothmpc learn controller"));
}

// `run` takes no replay option: it used to be accepted and ignored.
TEST(Cli, RunRefusesAReplayFlag) {
  const fs::path dir = FreshDir("cli_run_drive");
  const CliResult r = RunCli("run configs/default.json --drive mesh --out '" + (dir / "run").string() + "'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err,
            "clothmpc run: unknown option --drive; it takes --set /json/pointer=value, --out DIR, --quiet, --help "
            "(see clothmpc run --help)\n");
  EXPECT_FALSE(fs::exists(dir / "run"));
}

}  // namespace
}  // namespace clothmpc::testing
