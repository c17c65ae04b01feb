// Injected faults (tests/fixtures/test_plugins: solver/fault, model/fault, sensor/fault): a
// solver that throws, returns NaN, says infeasible or returns a wild (finite, "optimal")
// sequence, hangs past the time limit or crashes; a plant model that throws, turns NaN, hangs
// or crashes; a sensor that drops, duplicates, reorders, ages and corrupts samples. The
// controller must never command beyond the per-step bound or outside the workspace, must play
// the last good sequence on and then hold, and must say so; a crashing or hanging plug-in in a
// sweep fails only its own run; the B-SOM's gates count every bad sample. Short runs on
// configs/sim_lin.json (linear COM, deterministic clock unless a test needs the wall clock).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <signal.h>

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
using ::testing::HasSubstr;

const std::string kSource = CLOTHMPC_SOURCE_DIR;
const std::string kSimLin = kSource + "/configs/sim_lin.json";
const std::string kShort = kSource + "/configs/sweeps/short_traj.json";
constexpr int kHp = 25;             // configs/paper/sim_lin_traj6.json
constexpr double kMaxStep = 0.05;   // its max_step_m
// The guard's clamp is exact up to the rounding of one rotation into the local frame and back.
constexpr double kStepTolerance = 1e-12;

// A table of doubles with a header row.
struct Table {
  std::map<std::string, size_t> col;
  std::vector<std::vector<double>> rows;
  double at(size_t r, const std::string& name) const { return rows[r][col.at(name)]; }
};

Table ReadTable(const fs::path& p) {
  Table t;
  std::istringstream in(ReadFile(p));
  std::string line;
  std::getline(in, line);
  std::stringstream h(line);
  for (std::string f; std::getline(h, f, ',');) t.col[f] = t.col.size();
  while (std::getline(in, line)) {
    std::vector<double> row;
    std::stringstream s(line);
    for (std::string f; std::getline(s, f, ',');) row.push_back(std::stod(f));
    t.rows.push_back(row);
  }
  return t;
}

// A config on sim_lin, the short trajectory, the test plug-ins and the reference warm start (so
// that solver/fault's clamped initial guess follows the reference).
fs::path Config(const fs::path& dir, const json& over) {
  json c = {{"extends", kSimLin},
            {"reference", {{"trajectory", kShort}}},
            {"plugin_path", {CLOTHMPC_TEST_PLUGIN_DIR}},
            {"controller", {{"warm_start", "reference"}}},
            {"solver", {{"plugin", "solver/sqp"}}}};
  c.merge_patch(over);
  const fs::path p = dir / "c.json";
  WriteFile(p, c.dump(2));
  return p;
}

CliResult RunConfig(const fs::path& config, const fs::path& out) {
  return RunCli("run '" + config.string() + "' --quiet --out '" + out.string() + "'");
}

// Every command in log.csv: finite, each corner within `ub` of the previous command per world
// axis (the guard bounds each local axis by ub, so each world axis moves at most sqrt(3) ub),
// and inside the box when one is given.
void ExpectSafeCommands(const Table& log, double ub, const json& box = nullptr) {
  const char* c[6] = {"cmd_xL_m", "cmd_xR_m", "cmd_yL_m", "cmd_yR_m", "cmd_zL_m", "cmd_zR_m"};
  for (size_t r = 0; r < log.rows.size(); ++r) {
    for (int i = 0; i < 6; ++i) {
      const double v = log.at(r, c[i]);
      ASSERT_TRUE(std::isfinite(v)) << "step " << r << " " << c[i];
      if (r > 0) {
        EXPECT_LE(std::abs(v - log.at(r - 1, c[i])), std::sqrt(3.0) * ub + kStepTolerance) << "step " << r;
      }
      if (!box.is_null()) {
        EXPECT_GE(v, box["min_m"][i / 2].get<double>() - kStepTolerance) << "step " << r << " " << c[i];
        EXPECT_LE(v, box["max_m"][i / 2].get<double>() + kStepTolerance) << "step " << r << " " << c[i];
      }
    }
  }
}

struct SolverFault {
  std::string fault;
  bool counts_as_failure;  // wild sequences are "optimal": only the guard stops them
};

class SolverFaults : public ::testing::TestWithParam<SolverFault> {};

// Faulty solves 10..39 (30 > Hp): the loop plays the sequence of solve 9 on for Hp - 1 steps,
// then holds its last element, and takes fresh sequences again from solve 40.
TEST_P(SolverFaults, FallBackToTheLastGoodSequenceThenHoldAndReport) {
  const SolverFault& f = GetParam();
  const fs::path dir = FreshDir("fault_solver_" + f.fault);
  constexpr int kAt = 10, kCount = 30;
  const CliResult r = RunConfig(Config(dir, {{"solver", {{"plugin", "solver/fault"}, {"fault", f.fault}, {"at_step", kAt}, {"count", kCount}}}}),
                          dir / "out");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json k = ReadJson(dir / "out" / "kpis.json");
  const Table log = ReadTable(dir / "out" / "log.csv");
  ExpectSafeCommands(log, kMaxStep);
  EXPECT_LE(k["max_step_m"].get<double>(), kMaxStep + kStepTolerance);
  if (!f.counts_as_failure) {
    // Every solve "succeeded"; the step guard cut each 10 m jump to max_step_m.
    EXPECT_EQ(k["solver_failures"], 0);
    EXPECT_NEAR(k["max_step_m"].get<double>(), kMaxStep, kStepTolerance);
    return;
  }
  EXPECT_EQ(k["solver_failures"], kCount);
  EXPECT_EQ(k["fallback_steps"], kCount);
  EXPECT_EQ(k["held_steps"], kCount - (kHp - 1));
  EXPECT_EQ(k["solver_errors"], f.fault == "throw" ? kCount : 0);
  if (f.fault == "throw") {
    EXPECT_THAT(k["first_solver_error"].get<std::string>(), HasSubstr("injected failure at solve 10"));
  }
  EXPECT_THAT(r.err, HasSubstr(std::to_string(kCount - (kHp - 1)) + " held steps")) << "the fault is reported";
  for (int s = kAt; s < kAt + kCount; ++s) {
    EXPECT_EQ(log.at(s, "fallback"), 1) << s;
    EXPECT_EQ(log.at(s, "sequence_id"), log.at(kAt - 1, "sequence_id")) << "step " << s << " plays the last good sequence";
    EXPECT_EQ(log.at(s, "sequence_index"), s - kAt + 1) << s;  // counts on past the last element
  }
  // Held: the command stands still from the step after the sequence's last element.
  for (int s = kAt + kHp; s < kAt + kCount; ++s) {
    for (const char* c : {"cmd_xL_m", "cmd_yL_m", "cmd_zL_m", "cmd_xR_m", "cmd_yR_m", "cmd_zR_m"}) {
      EXPECT_EQ(log.at(s, c), log.at(s - 1, c)) << s << " " << c;
    }
  }
  EXPECT_EQ(log.at(kAt + kCount, "fallback"), 0) << "fresh sequences again after the fault";
}

INSTANTIATE_TEST_SUITE_P(Faults, SolverFaults,
                         ::testing::Values(SolverFault{"throw", true}, SolverFault{"nan", true},
                                           SolverFault{"infeasible", true}, SolverFault{"wild", false}),
                         [](const auto& info) { return info.param.fault; });

TEST(Compatibility, ASolverWrittenInCAgainstSdk13ClosesTheLoop) {
  // solver/sdk13 is plain C built against the ABI header exactly as SDK 1.3 shipped it
  // (tests/fixtures/sdk_1_3): the host of today runs it like any solver.
  const fs::path dir = FreshDir("compat_sdk13_solver");
  const CliResult r = RunConfig(Config(dir, {{"solver", {{"plugin", "solver/sdk13"}}}}), dir / "out");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json k = ReadJson(dir / "out" / "kpis.json");
  EXPECT_GT(k["steps"].get<int>(), 0);
  EXPECT_EQ(k["solver_failures"], 0);
  ExpectSafeCommands(ReadTable(dir / "out" / "log.csv"), kMaxStep);
}

TEST(Workspace, CommandsStayInTheBoxWhateverTheSolverReturns) {
  const fs::path dir = FreshDir("fault_workspace");
  // The free run first: the box is then set to cut its upward and sideways motion.
  ASSERT_EQ(RunConfig(Config(dir, json::object()), dir / "free").exit_code, 0);
  const Table free = ReadTable(dir / "free" / "log.csv");
  double z_max = -1e9, y_min = 1e9;
  for (size_t r = 0; r < free.rows.size(); ++r) {
    z_max = std::max({z_max, free.at(r, "cmd_zL_m"), free.at(r, "cmd_zR_m")});
    y_min = std::min({y_min, free.at(r, "cmd_yL_m"), free.at(r, "cmd_yR_m")});
  }
  const double z0 = free.at(0, "cmd_zL_m"), y0 = free.at(0, "cmd_yL_m");
  ASSERT_GT(z_max - z0, 0.005) << "the short trajectory lifts the corners";
  const json box = {{"min_m", {-1.0, y0 - 0.5 * (y0 - y_min), -1.0}}, {"max_m", {1.0, 1.0, z0 + 0.5 * (z_max - z0)}}};
  for (const std::string solver : {"solver/sqp", "solver/fault"}) {
    SCOPED_TRACE(solver);
    const fs::path out = dir / fs::path(solver).filename();
    json entry = {{"plugin", solver}};
    if (solver == "solver/fault") entry["fault"] = "wild";
    const CliResult r = RunConfig(Config(dir, {{"controller", {{"workspace", box}}}, {"solver", entry}}), out);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const Table log = ReadTable(out / "log.csv");
    ExpectSafeCommands(log, kMaxStep, box);
    EXPECT_GT(ReadJson(out / "kpis.json")["workspace_clamped_steps"].get<int>(), 0);
  }
}

TEST(Workspace, AStartOutsideTheBoxIsRejectedBeforeAnyStep) {
  const fs::path dir = FreshDir("fault_workspace_start");
  const json box = {{"min_m", {-1.0, -1.0, 5.0}}, {"max_m", {1.0, 1.0, 6.0}}};
  const CliResult r = RunConfig(Config(dir, {{"controller", {{"workspace", box}}}}), dir / "out");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("c.json: /controller/workspace = "));
  EXPECT_THAT(r.err, HasSubstr("outside the box"));
  EXPECT_FALSE(fs::exists(dir / "out"));
}

TEST(WallClock, ASolverThatHangsPastTheLimitIsAbandonedWhileTheLoopHolds) {
  const fs::path dir = FreshDir("fault_hang_wall");
  const CliResult r = RunConfig(Config(dir, {{"clock", "wall"}, {"solver", {{"plugin", "solver/fault"}, {"fault", "hang"}, {"at_step", 5}}}}),
                          dir / "out");
  // The run ends (it does not wait for the solver), its results are written, and it says so.
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_THAT(r.err, HasSubstr("solver/fault did not return"));
  const json k = ReadJson(dir / "out" / "kpis.json");
  EXPECT_EQ(k["solver_abandoned"], true);
  const Table log = ReadTable(dir / "out" / "log.csv");
  ASSERT_EQ(log.rows.size(), static_cast<size_t>(k["steps"].get<int>()));
  ExpectSafeCommands(log, kMaxStep);
  EXPECT_GT(k["held_steps"].get<int>(), 0);
  // Nothing after the hang: the last rows all play (then hold) the sequences before it.
  EXPECT_EQ(log.at(log.rows.size() - 1, "fallback"), 1);
}

TEST(WallClock, SolverErrorsFallBackAsInTheDeterministicLoop) {
  const fs::path dir = FreshDir("fault_throw_wall");
  const CliResult r = RunConfig(Config(dir, {{"clock", "wall"},
                                       {"solver", {{"plugin", "solver/fault"}, {"fault", "throw"}, {"probability", 0.5}, {"seed", 3}}}}),
                          dir / "out");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json k = ReadJson(dir / "out" / "kpis.json");
  EXPECT_GT(k["solver_errors"].get<int>(), 0);
  EXPECT_EQ(k["solver_errors"], k["solver_failures"]);
  ExpectSafeCommands(ReadTable(dir / "out" / "log.csv"), kMaxStep);
}

TEST(PlantFaults, NanStatesNeverReachTheRobotAndAThrowingPlantStopsWithItsMessage) {
  const fs::path dir = FreshDir("fault_plant");
  const json fault = {{"plugin", "model/fault"}, {"n_rows", 4}, {"at_step", 20}, {"fault", "nan"}};
  // A NaN plant: the sensor delivers NaN meshes, the observer rejects each (INVALID) and the
  // controller plans on from the last good estimate.
  const CliResult p = RunConfig(Config(dir, {{"som", fault}}), dir / "plant");
  ASSERT_EQ(p.exit_code, 0) << p.err;
  const json kp = ReadJson(dir / "plant" / "kpis.json");
  const Table lp = ReadTable(dir / "plant" / "log.csv");
  ExpectSafeCommands(lp, kMaxStep);
  EXPECT_EQ(kp["feedback_invalid"].get<int>(), static_cast<int>(lp.rows.size()) - 20);
  // A NaN backup model (the B-SOM's): the estimate turns NaN in step 20's prediction, so from
  // step 21 on no solve is attempted; the last good sequence plays on, then holds.
  const CliResult b = RunConfig(Config(dir, {{"bsom", fault}, {"observer", {{"plugin", "observer/bsom"}}}}), dir / "bsom");
  ASSERT_EQ(b.exit_code, 0) << b.err;
  const json k = ReadJson(dir / "bsom" / "kpis.json");
  const Table log = ReadTable(dir / "bsom" / "log.csv");
  ExpectSafeCommands(log, kMaxStep);
  const int bad = static_cast<int>(log.rows.size()) - 21;
  EXPECT_EQ(k["invalid_estimates"].get<int>(), bad);
  EXPECT_EQ(k["fallback_steps"], bad);
  EXPECT_EQ(k["held_steps"].get<int>(), std::max(0, bad - (kHp - 1)));
  EXPECT_THAT(b.err, HasSubstr(std::to_string(bad) + " non-finite estimates"));
  // A plant that raises: the run stops with the plug-in's message and writes no run folder.
  json throwing = fault;
  throwing["fault"] = "throw";
  const CliResult t = RunConfig(Config(dir, {{"som", throwing}}), dir / "throw");
  EXPECT_EQ(t.exit_code, 1);
  EXPECT_THAT(t.err, HasSubstr("model/fault: step: model/fault: injected failure at step 20"));
  EXPECT_FALSE(fs::exists(dir / "throw")) << "no partial run folder";
}

TEST(SweepFaults, ACrashingOrHangingPlugInFailsOnlyItsOwnRun) {
  const fs::path dir = FreshDir("fault_sweep");
  const json solvers = {{{"plugin", "solver/sqp"}},
                        {{"plugin", "solver/fault"}, {"fault", "crash"}, {"at_step", 3}},
                        {{"plugin", "solver/fault"}, {"fault", "hang"}, {"at_step", 3}},
                        {{"plugin", "solver/fault"}, {"fault", "throw"}}};
  const json soms = {{{"plugin", "model/fault"}, {"fault", "crash"}, {"at_step", 3}},
                     {{"plugin", "model/fault"}, {"fault", "hang"}, {"at_step", 3}}};
  json m = {{"format", "clothmpc-sweep/1"},
            {"base", kSimLin},
            {"set", {{"/reference/trajectory", kShort}, {"/plugin_path", {CLOTHMPC_TEST_PLUGIN_DIR}}}},
            {"axes", {{{"pointer", "/solver"}, {"values", solvers}}}}};
  WriteFile(dir / "solvers.json", m.dump(2));
  m["set"]["/solver"] = {{"plugin", "solver/sqp"}};
  m["axes"] = {{{"pointer", "/som"}, {"values", soms}}};
  WriteFile(dir / "soms.json", m.dump(2));
  struct Expect {
    std::string file;
    int runs, failed;
  };
  for (const Expect& e : {Expect{"solvers.json", 4, 2}, Expect{"soms.json", 2, 2}}) {
    SCOPED_TRACE(e.file);
    const fs::path out = dir / ("out_" + e.file);
    const CliResult r = RunCli("sweep '" + (dir / e.file).string() + "' --out '" + out.string() + "' -j 2 --time-limit-s 4");
    EXPECT_EQ(r.exit_code, 1) << r.err;
    EXPECT_THAT(r.err, HasSubstr(std::to_string(e.failed) + " of " + std::to_string(e.runs) + " runs failed"));
    const json plan = ReadJson(out / "matrix.resolved.json");
    int crashed = 0, hung = 0, finished = 0;
    for (const json& run : plan["runs"]) {
      const fs::path folder = out / "runs" / run["hash"].get<std::string>();
      if (fs::exists(folder / "kpis.json")) {
        ++finished;
        EXPECT_FALSE(fs::exists(folder / "failed.json"));
        continue;
      }
      const json f = ReadJson(folder / "failed.json");
      if (f["timed_out"] == true) {
        ++hung;
        EXPECT_EQ(f["signal"], SIGKILL);
      } else {
        ++crashed;
        EXPECT_EQ(f["signal"], SIGSEGV);
      }
      EXPECT_FALSE(fs::exists(folder / "log.csv")) << "a failed run leaves no partial log";
    }
    EXPECT_EQ(crashed, 1);
    EXPECT_EQ(hung, 1);
    EXPECT_EQ(finished, e.runs - 2) << "the throwing solver's run finishes: it falls back and holds";
  }
}

// The sensor path: drop 10 %, duplicate 10 %, reorder 10 %, stale 10 %, corrupt 5 % of the
// captures (seeded). With the B-SOM's order gate every duplicate copy, overtaken sample and
// stale one is LATE and every corrupt one INVALID; without it (the authors' Algorithm 1)
// duplicates and overtaken samples within Δt_max are blended. Every delivered sample is
// counted once, the estimate stays finite, and the loop runs to its end.
TEST(SensorFaults, TheBsomGatesCountDroppedDuplicatedReorderedAndStaleSamples) {
  const fs::path dir = FreshDir("fault_sensor");
  const json bsom = ReadJson(kSimLin)["com"];
  for (const bool gate : {true, false}) {
    SCOPED_TRACE(gate ? "order gate" : "no order gate");
    const fs::path out = dir / (gate ? "gate" : "nogate");
    const fs::path report = dir / (gate ? "gate.json" : "nogate.json");
    json observer = {{"plugin", "observer/bsom"}, {"max_distance_m", 1.0}};
    if (gate) observer["order_gate"] = true;
    const CliResult r = RunConfig(Config(dir, {{"bsom", bsom},
                                         {"observer", observer},
                                         {"sensor", {{"plugin", "sensor/fault"}, {"drop", 0.1}, {"duplicate", 0.1}, {"reorder", 0.1},
                                                     {"stale", 0.1}, {"corrupt", 0.05}, {"seed", 11}, {"report_file", report.string()}}}}),
                            out);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const json s = ReadJson(report);
    const json k = ReadJson(out / "kpis.json");
    for (const char* what : {"dropped", "duplicated", "reordered", "stale", "corrupt"}) EXPECT_GT(s[what].get<int>(), 0) << what;
    // Every capture is delivered once, a duplicated one twice, a dropped one never; a sample
    // held back for reordering at the very end is never delivered.
    const int expected = s["captured"].get<int>() - s["dropped"].get<int>() + s["duplicated"].get<int>();
    EXPECT_LE(s["delivered"].get<int>(), expected);
    EXPECT_GE(s["delivered"].get<int>(), expected - 1);
    EXPECT_EQ(k["feedback_accepted"].get<int>() + k["feedback_late"].get<int>() + k["feedback_far"].get<int>() +
                  k["feedback_invalid"].get<int>(),
              s["delivered"].get<int>())
        << "the host counts every delivered sample once";
    const int late = gate ? s["duplicated"].get<int>() + s["reordered"].get<int>() + s["stale"].get<int>() : s["stale"].get<int>();
    EXPECT_EQ(k["feedback_late"], late);
    EXPECT_EQ(k["feedback_invalid"], s["corrupt"]);
    EXPECT_EQ(k["feedback_far"], 0);
    EXPECT_EQ(k["feedback_accepted"].get<int>(), s["delivered"].get<int>() - late - s["corrupt"].get<int>());
    const Table log = ReadTable(out / "log.csv");
    for (size_t i = 0; i < log.rows.size(); ++i) ASSERT_TRUE(std::isfinite(log.at(i, "est_xL_m"))) << i;
    ExpectSafeCommands(log, kMaxStep);
  }
}

}  // namespace
}  // namespace clothmpc::testing
