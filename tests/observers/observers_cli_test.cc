// The observer plug-ins end to end through the clothmpc CLI: the B-SOM with vision at 10 Hz and
// 100 ms latency like the real camera (paper Sec. IV-C), its W_V = 0 run against an open-loop
// B-SOM, the filter chain, the filters as observers, and the config errors a user sees.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "cli_runner.h"

namespace clothmpc::testing {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

// The B-SOM of configs/sim_lin.json's COM and SOM (learned θ, n = 4, Ts = 20 ms).
const char* kBsom =
    R"({"plugin":"model/linear_com","n_rows":4,)"
    R"("stiffness_n_per_m":[-41.7998405537012,-39.1879707090799,-91.4967890838762],)"
    R"("damping_n_s_per_m":[-1.72864429464933,-1.33085664353071,-2.2554123678956],)"
    R"("delta_l0z_m":0.0709542759848484})";

// A plant that differs from the B-SOM: Δl0z 5 cm instead of 7.1 cm (it hangs lower), so the
// open-loop B-SOM drifts from it and every accepted sample would move the estimate.
const char* kMismatchedPlant =
    R"({"plugin":"model/linear_com","n_rows":4,)"
    R"("stiffness_n_per_m":[-41.7998405537012,-39.1879707090799,-91.4967890838762],)"
    R"("damping_n_s_per_m":[-1.72864429464933,-1.33085664353071,-2.2554123678956],)"
    R"("delta_l0z_m":0.05})";

// Vision as on the robot: a mesh every 100 ms, delivered 100 ms after capture.
const char* kCamera = R"({"plugin":"sensor/ideal","period_s":0.1,"latency_s":0.1})";
// A sensor whose meshes never arrive within the run: the B-SOM runs open loop.
const char* kNeverDelivers = R"({"plugin":"sensor/ideal","period_s":0.1,"latency_s":1000000})";

std::string Set(const std::string& pointer, const std::string& json) {
  return " --set '" + pointer + "=" + json + "'";
}

struct RunOutcome {
  int exit_code = -1;
  std::string err;
  fs::path dir;
  nlohmann::json kpis;
};

RunOutcome RunDefault(const std::string& name, const std::string& sets) {
  RunOutcome r;
  r.dir = FreshDir("observers_" + name);
  const CliResult c = RunCli("run configs/sim_lin.json -q --out " + r.dir.string() + sets);
  r.exit_code = c.exit_code;
  r.err = c.err;
  if (c.exit_code == 0) r.kpis = ReadJson(r.dir / "kpis.json");
  return r;
}

// KPI1 of configs/sim_lin.json as shipped (observer/none, the plant state every step), run once.
double DefaultKpi1() {
  static const double kpi1 = [] {
    const RunOutcome r = RunDefault("default", "");
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return r.exit_code == 0 ? r.kpis["kpi1_m"].get<double>() : NAN;
  }();
  return kpi1;
}

// log.csv as rows of text fields, without compute_s (wall time, differs between runs).
std::vector<std::vector<std::string>> LogWithoutTimes(const fs::path& file) {
  std::istringstream in(ReadFile(file));
  std::string line;
  std::vector<std::vector<std::string>> rows;
  // compute_s is wall time; the vis_ columns are the measurement stream itself, which the
  // compared runs receive differently by design.
  std::vector<bool> skip;
  while (std::getline(in, line)) {
    std::vector<std::string> fields;
    std::stringstream ls(line);
    for (std::string f; std::getline(ls, f, ',');) fields.push_back(f);
    if (rows.empty()) {
      for (const std::string& name : fields) {
        skip.push_back(name == "compute_s" || name.rfind("vis_", 0) == 0);
      }
    }
    std::vector<std::string> kept;
    for (size_t i = 0; i < fields.size(); ++i) {
      if (i >= skip.size() || !skip[i]) kept.push_back(fields[i]);
    }
    rows.push_back(std::move(kept));
  }
  return rows;
}

TEST(ObserversCli, TheFourObserversAreListedWithTheirKeys) {
  const CliResult list = RunCli("plugins --json");
  ASSERT_EQ(list.exit_code, 0) << list.err;
  std::map<std::string, std::string> kinds;
  for (const auto& p : nlohmann::json::parse(list.out)) {
    kinds[p["name"].get<std::string>()] = p["kind"].get<std::string>();
  }
  for (const char* name : {"observer/ema", "observer/sma", "observer/wma", "observer/bsom"}) {
    EXPECT_EQ(kinds[name], "observer") << name;
  }
  const CliResult d = RunCli("plugins --describe observer/bsom");
  ASSERT_EQ(d.exit_code, 0) << d.err;
  EXPECT_THAT(d.out, HasSubstr("/vision_weight  a number in [0, 1]; default 0.2"));
  EXPECT_THAT(d.out, HasSubstr("/max_delay_steps  an integer in [0, 1000]; default 12"));
  EXPECT_THAT(d.out, HasSubstr("/max_distance_m  a number > 0 [m]; default 0.03"));
  EXPECT_THAT(d.out, HasSubstr("/delay_rounding  one of \"floor\", \"ceil\"; default \"floor\""));
  EXPECT_THAT(RunCli("plugins --describe observer/ema").out,
              HasSubstr("/alpha  a number in (0, 1]; default 0.66"));
}

TEST(ObserversCli, TheBsomWithDelayedTenHertzVisionTracksLikeTheDefaultRun) {
  const RunOutcome r = RunDefault("bsom", Set("/observer", R"({"plugin":"observer/bsom"})") +
                                       Set("/bsom", kBsom) + Set("/sensor", kCamera));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.kpis["plugins"]["observer"], "observer/bsom");
  // The host filled the observer's model from /bsom.
  const nlohmann::json resolved = ReadJson(r.dir / "config.resolved.json");
  EXPECT_EQ(resolved["observer"]["model"]["delta_l0z_m"], 0.0709542759848484);
  EXPECT_EQ(resolved["observer"]["vision_weight"], 0.2);
  const double kpi1 = r.kpis["kpi1_m"].get<double>();
  const double reference = DefaultKpi1();
  std::printf("KPI1: default %.9g m, B-SOM with 10 Hz / 100 ms vision %.9g m\n", reference, kpi1);
  // "Tracks": within 5 % of the default run, which sees the plant every step.
  EXPECT_LT(kpi1, 1.05 * reference);
  // Sharper: the B-SOM is the plant's model, stepped with the same grasps, so it equals the
  // plant up to round-off and every sample, brought forward by its 5 steps, lands on it; a
  // wrong step count or blend would move the estimate and the KPI by far more than 1e-6.
  EXPECT_NEAR(kpi1, reference, 1e-6 * reference);
  // The host counts the outcomes: a 14 s run with a capture every 0.1 s and every sample
  // 5 steps old (< Δt_max = 12 steps) and on the model: ~139 accepted, none late or far.
  EXPECT_GT(r.kpis["feedback_accepted"].get<int>(), 130);
  EXPECT_EQ(r.kpis["feedback_late"], 0);
  EXPECT_EQ(r.kpis["feedback_far"], 0);
}

TEST(ObserversCli, WithZeroVisionWeightTheRunEqualsTheOpenLoopBackupModel) {
  const std::string common = Set("/som", kMismatchedPlant) + Set("/bsom", kBsom);
  const RunOutcome closed = RunDefault(
      "w0", common + Set("/sensor", kCamera) +
                Set("/observer", R"({"plugin":"observer/bsom","vision_weight":0})"));
  const RunOutcome open = RunDefault(
      "open", common + Set("/sensor", kNeverDelivers) +
                  Set("/observer", R"({"plugin":"observer/bsom","vision_weight":0.2})"));
  const RunOutcome fed = RunDefault(
      "w02", common + Set("/sensor", kCamera) +
                 Set("/observer", R"({"plugin":"observer/bsom","vision_weight":0.2})"));
  ASSERT_EQ(closed.exit_code, 0) << closed.err;
  ASSERT_EQ(open.exit_code, 0) << open.err;
  ASSERT_EQ(fed.exit_code, 0) << fed.err;
  std::printf("KPI1, mismatched plant: W_V = 0 %.9g m, open loop %.9g m, W_V = 0.2 %.9g m\n",
              closed.kpis["kpi1_m"].get<double>(), open.kpis["kpi1_m"].get<double>(),
              fed.kpis["kpi1_m"].get<double>());
  // Every logged number (outputs, commands, inputs, solver statuses), bit for bit.
  EXPECT_EQ(LogWithoutTimes(closed.dir / "log.csv"), LogWithoutTimes(open.dir / "log.csv"));
  EXPECT_EQ(closed.kpis["kpi1_m"], open.kpis["kpi1_m"]);
  // With W_V = 0.2 the same samples do act, so the equality above is not vacuous.
  EXPECT_NE(fed.kpis["kpi1_m"], open.kpis["kpi1_m"]);
}

TEST(ObserversCli, TheBsomWithAnEmaFilterChainRuns) {
  const std::string observer = R"({"plugin":"observer/bsom","filter":{"plugin":"observer/ema"}})";
  const RunOutcome r = RunDefault(
      "bsom_ema", Set("/observer", observer) + Set("/bsom", kBsom) + Set("/sensor", kCamera));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json resolved = ReadJson(r.dir / "config.resolved.json");
  EXPECT_EQ(resolved["observer"]["filter"]["alpha"], 0.66) << "the nested entry gets defaults";
  // The EMA lags the mesh, so the B-SOM is pulled slightly off the plant; measured 1.107 mm
  // (default 1.186 mm). Within 1.5 x the default run.
  std::printf("KPI1: B-SOM + EMA %.9g m\n", r.kpis["kpi1_m"].get<double>());
  EXPECT_LT(r.kpis["kpi1_m"].get<double>(), 1.5 * DefaultKpi1());
}

TEST(ObserversCli, TheEmaRunsAsTheObserver) {
  // The paper's filter alone (observer/sma and observer/wma share its engine and vtable code).
  const RunOutcome r = RunDefault("ema", Set("/observer", R"({"plugin":"observer/ema"})"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.kpis["plugins"]["observer"], "observer/ema");
  // The estimate is the filtered mesh, which lags the plant by about (1 - α)/α samples: the
  // loop tracks worse than with the plant state but stays bounded (measured 21.8 mm).
  const double kpi1 = r.kpis["kpi1_m"].get<double>();
  std::printf("KPI1 with observer/ema as the observer: %.9g m\n", kpi1);
  EXPECT_TRUE(std::isfinite(kpi1));
  EXPECT_LT(kpi1, 0.05);
}

TEST(ObserversCli, BadValuesAreRejectedWithExit2AndNothingWritten) {
  const fs::path out = FreshDir("observers_bad") / "run";
  CliResult r = RunCli("run configs/sim_lin.json --out " + out.string() +
                       Set("/observer", R"({"plugin":"observer/bsom","vision_weight":1.5})"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "--set: /observer/vision_weight = 1.5; expected a number in [0, 1]\n");
  r = RunCli("run configs/sim_lin.json --out " + out.string() +
             Set("/observer", R"({"plugin":"observer/bsom","delay_rounding":"round"})"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err,
            "--set: /observer/delay_rounding = \"round\"; expected one of \"floor\", \"ceil\"\n");
  r = RunCli("run configs/sim_lin.json --out " + out.string() +
             Set("/observer", R"({"plugin":"observer/bsom","history_steps":5})"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("observer/bsom: /history_steps = 5 is smaller than "
                               "/max_delay_steps = 12"));
  r = RunCli("run configs/sim_lin.json --out " + out.string() +
             Set("/observer", R"({"plugin":"observer/bsom","filter":{"plugin":"observer/none"}})"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("observer/none is an estimator"));
  r = RunCli("run configs/sim_lin.json --out " + out.string() +
             Set("/observer", R"({"plugin":"observer/ema","alpha":0})"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "--set: /observer/alpha = 0; expected a number in (0, 1]\n");
  EXPECT_FALSE(fs::exists(out)) << "a rejected config must not create its run folder";
}

}  // namespace
}  // namespace clothmpc::testing
