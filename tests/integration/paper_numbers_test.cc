// The authors' recorded numbers are the tests (docs/method.md §8): the paper's linear closed loop
// on trajectory 6 must give KPI1 = 1.1856 mm within 1 % with every solver plug-in.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <sstream>
#include <vector>

#include "cli_runner.h"

namespace clothmpc::testing {
namespace {

namespace fs = std::filesystem;

constexpr double kAuthorsKpi1Mm = 1.1856;  // docs/method.md §8 / LearntCtrl_Data.csv W1_RwdE_Qk_Du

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

TEST(Default, ShipsTheAuthorsLutRow) {
  // configs/default.json writes the LUT row (n 4, Ts 20 ms) out for its COM and B-SOM so that
  // it runs without the data pack: the numbers must be the authors'.
  const fs::path lut = DataPack() / "model" / "ThetaMdl_LUT.csv";
  ASSERT_TRUE(fs::exists(lut)) << "the authors' data pack is missing (looked at " << DataPack() << ")";
  std::vector<double> row;
  {
    std::istringstream in(ReadFile(lut));
    std::string line;
    while (std::getline(in, line)) {
      std::vector<double> v;
      std::stringstream ls(line);
      std::string cell;
      while (std::getline(ls, cell, ',')) v.push_back(std::stod(cell));
      if (v.size() == 9 && v[0] == 4 && std::abs(v[1] - 0.02) < 1e-12) row = v;
    }
  }
  ASSERT_EQ(row.size(), 9u) << "no n 4, Ts 0.02 row in " << lut;
  const nlohmann::json cfg = ReadJson(fs::path(CLOTHMPC_SOURCE_DIR) / "configs" / "default.json");
  for (const char* slot : {"com", "bsom"}) {
    const nlohmann::json& m = cfg[slot];
    for (int a = 0; a < 3; ++a) {
      EXPECT_DOUBLE_EQ(m["stiffness_n_per_m"][a].get<double>(), row[2 + a]) << slot;
      EXPECT_DOUBLE_EQ(m["damping_n_s_per_m"][a].get<double>(), row[5 + a]) << slot;
    }
    EXPECT_DOUBLE_EQ(m["delta_l0z_m"].get<double>(), row[8]) << slot;
  }
}

}  // namespace
}  // namespace clothmpc::testing
