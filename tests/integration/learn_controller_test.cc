// `clothmpc learn controller` end to end: tiny REPS and greedy runs on the linear closed loop
// (configs/sim_lin.json on solver/sqp), the learned config reproduces the reported KPI1,
// resume, a rollout that cannot finish, bad input (exit 2, nothing written) and --all's
// report with the ranking check.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "cli_runner.h"

namespace clothmpc::testing {
namespace {

namespace fs = std::filesystem;

const std::string kTinyReps = "configs/paper/learn_ctrl/W3_RwdE_Qk_Du.json --quiet --set /epochs=2 --set /samples=4";

TEST(LearnController, TinyRepsRunWritesAResultThatItsLearnedConfigReproduces) {
  const fs::path out = FreshDir("learn_ctrl_tiny");
  const CliResult r = RunCli("learn controller " + kTinyReps + " --out '" + out.string() + "' -j 2");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json res = ReadJson(out / "result.json");
  EXPECT_EQ(res["structure"], "W3");
  EXPECT_EQ(res["epochs"], 2);
  // 2 epochs x (4 samples + the mean) + the final run, unless an epoch was all saturated.
  EXPECT_GE(res["rollouts"].get<int>(), 11);
  EXPECT_EQ(res["failed_rollouts"], 0);
  // W3: the weights are normalised to a maximum of 1, and R = Q 10^κ on every axis.
  const double qmax = std::max({res["q"][0].get<double>(), res["q"][1].get<double>(), res["q"][2].get<double>()});
  EXPECT_NEAR(qmax, 1.0, 1e-12);
  const double ratio = std::pow(10.0, res["theta"]["kappa"].get<double>());
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(res["r_over_q"][a].get<double>(), ratio, 1e-12 * ratio);
  // A stable linear loop on trajectory 6: the paper's millimetre range, not a diverged run.
  EXPECT_GT(res["kpi1_mm"].get<double>(), 1.0);
  EXPECT_LT(res["kpi1_mm"].get<double>(), 20.0);
  EXPECT_TRUE(fs::exists(out / "final_run" / "log.csv"));
  EXPECT_FALSE(fs::exists(out / "rollouts")) << "the workers' scratch folders are removed";
  // The learned config is a run config: `clothmpc run` gives the same KPI1 (deterministic).
  const CliResult run = RunCli("run '" + (out / "config.learned.json").string() + "' --quiet --out '" + (out / "again").string() + "'");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_DOUBLE_EQ(1000.0 * ReadJson(out / "again" / "kpis.json")["kpi1_m"].get<double>(), res["kpi1_mm"].get<double>());
  // Resume: a killed run (last epoch's marker gone) continues and ends where it would have.
  const std::string epoch2 = ReadFile(out / "epochs" / "epoch_0002_distribution.csv");
  fs::remove(out / "epochs" / "epoch_0002_distribution.csv");
  const CliResult resumed = RunCli("learn controller " + kTinyReps + " --out '" + out.string() + "' -j 1");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  EXPECT_EQ(ReadFile(out / "epochs" / "epoch_0002_distribution.csv"), epoch2);
  EXPECT_EQ(ReadJson(out / "result.json")["kpi1_mm"], res["kpi1_mm"]);
  // Another config in the same folder is refused.
  const CliResult other = RunCli("learn controller " + kTinyReps + " --set /seed=7 --out '" + out.string() + "'");
  EXPECT_EQ(other.exit_code, 2);
  EXPECT_NE(other.err.find("holds a run of another config (first difference at /seed)"), std::string::npos) << other.err;
}

TEST(LearnController, GreedySearchFindsTheStabilityEdgeOfRoverQ) {
  // Exps5 at Ts 20 ms, Hp 25, shortened: 3 epochs of 6 samples.
  const fs::path out = FreshDir("learn_ctrl_greedy");
  const std::string args = "learn controller configs/paper/learn_ctrl_rq/ts20_hp25.json --quiet --set /epochs=3 --set /samples=6";
  const CliResult r = RunCli(args + " --out '" + out.string() + "' -j 2");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json res = ReadJson(out / "result.json");
  EXPECT_EQ(res["learner"], "greedy");
  EXPECT_EQ(res["q"][0], 1.0);
  // The authors' lowest stable r/q is 0.165-0.175 (docs/method.md §4.3); here (Ipopt and SQP
  // agree) R/Q = 0.15 is unstable (KPI1 ~8 mm) and 0.17 gives 1.182 mm. Three short epochs
  // must land between the unstable side and the authors' final R/Q = 0.2.
  const double rq = res["r_over_q"][0].get<double>();
  EXPECT_GT(rq, 0.15);
  EXPECT_LT(rq, 0.2);
  EXPECT_LT(res["kpi1_mm"].get<double>(), 1.19);
  // greedy.csv: the upper bound tightens, the lower bound rises.
  const std::string csv = ReadFile(out / "greedy.csv");
  EXPECT_EQ(csv.rfind("epoch,sample,r,reward,r_lower,r_upper,best_r,best_reward\n", 0), 0u);
  // Started again: every epoch is on disk, so only the final run is rolled out.
  const CliResult again = RunCli(args + " --out '" + out.string() + "'");
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_EQ(ReadFile(out / "greedy.csv"), csv);
  EXPECT_EQ(ReadJson(out / "result.json")["r_over_q"], res["r_over_q"]);
}

TEST(LearnController, RolloutsThatCannotFinishFailTheRunWithAReason) {
  // Every rollout is killed at the time limit: every reward is min_reward, the epoch repeats
  // and the run stops with the REPS error instead of learning from nothing.
  const fs::path out = FreshDir("learn_ctrl_timeout");
  const CliResult r = RunCli("learn controller " + kTinyReps + " --set /rollout_time_limit_s=0.0001 --set /samples=2 --out '" +
                             out.string() + "'");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("every reward saturated at min_reward"), std::string::npos) << r.err;
}

TEST(LearnController, BadInputIsOneClearLineAndWritesNothing) {
  const fs::path out = FreshDir("learn_ctrl_bad");
  const fs::path target = out / "never";
  struct Case {
    std::string args, message;
  };
  const std::vector<Case> cases = {
      {kTinyReps + " --set /structure=\"W4\"", "/structure = \"W4\""},
      {kTinyReps + " --set /learner=\"greedy\"", "/structure = \"W3\"; expected W1 with learner greedy"},
      {kTinyReps + " --set /experiment=\"missing.json\"", "/experiment = \"missing.json\""},
      {kTinyReps + " --set '/set={\"/controller/horizon_steps\": 0}'", "/controller/horizon_steps = 0"},
      {kTinyReps + " --set '/parameters/mean=[0.5, 0.5]'", "/parameters/mean"},
      {kTinyReps + " --set /samples=1", "/samples = 1"},
  };
  for (const Case& c : cases) {
    const CliResult r = RunCli("learn controller " + c.args + " --out '" + target.string() + "'");
    EXPECT_EQ(r.exit_code, 2) << c.args << "\n" << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.args << "\n" << r.err;
    EXPECT_FALSE(fs::exists(target)) << c.args;
  }
  const CliResult none = RunCli("learn controller --all '" + (out / "empty").string() + "'");
  EXPECT_EQ(none.exit_code, 2);
  EXPECT_NE(none.err.find("no such folder"), std::string::npos) << none.err;
}

TEST(LearnController, AllWritesTheReportWithTheRankingBesideTheAuthors) {
  // The four variants of one group (W1, RwdE), one epoch each.
  const fs::path dir = FreshDir("learn_ctrl_all");
  const fs::path configs = dir / "configs";
  fs::create_directories(configs);
  const fs::path source = fs::path(CLOTHMPC_SOURCE_DIR) / "configs" / "paper" / "learn_ctrl";
  for (const char* v : {"Qk_u", "Qk_Du", "Qa_u", "Qa_Du"}) {
    nlohmann::json c = ReadJson(source / (std::string("W1_RwdE_") + v + ".json"));
    c["extends"] = (source / "base.json").string();
    c["epochs"] = 1;
    c["samples"] = 3;
    WriteFile(configs / (std::string("W1_RwdE_") + v + ".json"), c.dump(2));
  }
  const CliResult r = RunCli("learn controller --all '" + configs.string() + "' --quiet -j 2 --out '" + (dir / "out").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string md = ReadFile(dir / "out" / "report.md");
  EXPECT_NE(md.find("| W1_RwdE_Qk_Du | 1 |"), std::string::npos) << md;
  EXPECT_NE(md.find("constant Q with Δu has the lowest KPI1"), std::string::npos) << md;
  const std::string csv = ReadFile(dir / "out" / "report.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 5);
  if (fs::exists(DataPack() / "model" / "LearntCtrl_Data.csv")) {
    // The authors' Exps3 row W1_RwdE_Qk_Du: R 0.1707, KPI1 1.1856 mm.
    EXPECT_NE(md.find("0.171, 0.171, 0.171 | 1.1856 |"), std::string::npos) << md;
    EXPECT_NE(md.find("| 1 of 1 |"), std::string::npos) << "the authors' own ranking holds in their group\n" << md;
  } else {
    std::cout << "[ NOTE ] the authors' data pack is missing (" << DataPack()
              << "): the report's authors' columns were not checked\n";
    EXPECT_NE(md.find("not found"), std::string::npos) << md;
  }
}

}  // namespace
}  // namespace clothmpc::testing
