// The authors' recorded numbers are the tests (method-notes §8): the paper's linear closed loop
// on trajectory 6 must give KPI1 = 1.1856 mm within 1 % with every solver plug-in.
#include <gtest/gtest.h>

#include <filesystem>

#include "cli_runner.h"

namespace clothmpc::testing {
namespace {

namespace fs = std::filesystem;

constexpr double kAuthorsKpi1Mm = 1.1856;  // method-notes §8 / LearntCtrl_Data.csv W1_RwdE_Qk_Du

class SimLinTraj6 : public ::testing::TestWithParam<std::string> {};

TEST_P(SimLinTraj6, ReproducesTheAuthorsKpi1) {
  ASSERT_TRUE(fs::exists(DataPack() / "model" / "ThetaMdl_LUT.csv"))
      << "the authors' data pack is missing (looked at " << DataPack()
      << "); configs/paper/sim_lin_traj6.json takes its parameters from the authors' LUT";
  const fs::path out = FreshDir("simlin_" + GetParam().substr(GetParam().find('/') + 1));
  const CliResult r = RunCli("run configs/paper/sim_lin_traj6.json -q --set /solver/plugin=" +
                             GetParam() + " --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json k = ReadJson(out / "kpis.json");
  const double kpi1_mm = k["kpi1_m"].get<double>() * 1e3;
  RecordProperty("kpi1_mm", std::to_string(kpi1_mm));
  EXPECT_NEAR(kpi1_mm, kAuthorsKpi1Mm, 0.01 * kAuthorsKpi1Mm) << GetParam();
  EXPECT_EQ(k["solver_failures"], 0);
  EXPECT_LT(k["max_link_error_m"].get<double>(), 1e-6);
}

INSTANTIATE_TEST_SUITE_P(EverySolver, SimLinTraj6,
                         ::testing::Values("solver/ipopt", "solver/nlopt", "solver/sqp"),
                         [](const auto& info) { return info.param.substr(info.param.find('/') + 1); });

TEST(Default, ShipsTheSameNumbersAsTheLut) {
  // configs/default.json writes the LUT row out, so it must run the same experiment without
  // the data pack: identical KPI1 to the paper config.
  const fs::path d = FreshDir("default_vs_paper");
  ASSERT_EQ(RunCli("run configs/default.json -q --out " + (d / "default").string()).exit_code, 0);
  ASSERT_EQ(RunCli("run configs/paper/sim_lin_traj6.json -q --out " + (d / "paper").string()).exit_code, 0);
  EXPECT_EQ(ReadJson(d / "default" / "kpis.json")["kpi1_m"], ReadJson(d / "paper" / "kpis.json")["kpi1_m"]);
}

}  // namespace
}  // namespace clothmpc::testing
