// The authors' LUT (data pack model/ThetaMdl_LUT.csv) is the REPS-weighted mean (ε = 0.5) of
// their per-recording learned θ (model/LearntMdl_Data.csv) after their filter (docs/method.md
// §4.2): RepsWeightedMean must rebuild all 8 rows from the 84 runs.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "clothmpc/common/paths.h"
#include "clothmpc/learn/reps.h"

namespace clothmpc::learn {
namespace {

namespace fs = std::filesystem;

std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> f;
  std::stringstream s(line);
  for (std::string x; std::getline(s, x, ',');) f.push_back(x);
  return f;
}

TEST(LutWeightedMean, RebuildsTheAuthorsLutFromTheirPerRecordingRuns) {
  const fs::path data = DataDir();
  ASSERT_FALSE(data.empty()) << "the authors' data pack is missing ($CLOTHMPC_DATA or ../shared/data): this test did not run";
  std::ifstream runs(data / "model" / "LearntMdl_Data.csv");
  ASSERT_TRUE(runs) << data / "model" / "LearntMdl_Data.csv";
  std::string line;
  std::getline(runs, line);
  const std::vector<std::string> header = Split(line);
  auto col = [&](const std::string& name) {
    return static_cast<size_t>(std::find(header.begin(), header.end(), name) - header.begin());
  };
  // (nCOM, Ts ms) -> rows of θ and rewards.
  std::map<std::pair<int, int>, std::vector<std::vector<double>>> groups;
  while (std::getline(runs, line)) {
    const std::vector<std::string> f = Split(line);
    const int set = std::stoi(f[col("ExpSetN")]), traj = std::stoi(f[col("NExp")]);
    // Dropped by the authors: sets 0, 1, 2, 11 and every trajectory but 8, 9 and 11.
    if (set <= 2 || set == 11 || !(traj == 8 || traj == 9 || traj == 11)) continue;
    std::vector<double> row;
    for (const char* c : {"Th_stiffness_x", "Th_stiffness_y", "Th_stiffness_z", "Th_damping_x", "Th_damping_y",
                          "Th_damping_z", "Th_z_sum", "Rwd"}) {
      row.push_back(std::stod(f[col(c)]));
    }
    row.back() = std::max(row.back(), -1200.0);  // rewards clipped at −1200
    const int ts_ms = static_cast<int>(std::lround(1000 * std::stod(f[col("Ts")])));
    groups[{std::stoi(f[col("nCOM")]), ts_ms}].push_back(row);
  }
  // Row counts per (n, Ts) as docs/method.md §4.2 lists them.
  const std::map<std::pair<int, int>, size_t> counts = {{{4, 10}, 23}, {{4, 15}, 7}, {{4, 20}, 7}, {{4, 25}, 6},
                                                        {{7, 10}, 16}, {{7, 15}, 6}, {{7, 20}, 5}, {{7, 25}, 4}};
  std::ifstream lut(data / "model" / "ThetaMdl_LUT.csv");
  int checked = 0;
  while (std::getline(lut, line)) {
    const std::vector<std::string> f = Split(line);
    const std::pair<int, int> key{std::stoi(f[0]), static_cast<int>(std::lround(1000 * std::stod(f[1])))};
    ASSERT_EQ(groups[key].size(), counts.at(key)) << "n " << key.first << " Ts " << key.second;
    Eigen::MatrixXd thetas(static_cast<Eigen::Index>(groups[key].size()), 7);
    Eigen::VectorXd rewards(thetas.rows());
    for (Eigen::Index i = 0; i < thetas.rows(); ++i) {
      for (int j = 0; j < 7; ++j) thetas(i, j) = groups[key][static_cast<size_t>(i)][static_cast<size_t>(j)];
      rewards[i] = groups[key][static_cast<size_t>(i)][7];
    }
    const Eigen::VectorXd mean = RepsWeightedMean(thetas, rewards, 0.5);
    for (int j = 0; j < 7; ++j) {
      const double authors = std::stod(f[static_cast<size_t>(2 + j)]);
      // §8: reproduced to < 6e−4 relative (most entries < 1e−5).
      EXPECT_LT(std::abs(mean[j] - authors), 6e-4 * std::abs(authors))
          << "n " << key.first << " Ts " << key.second << " entry " << j << ": " << mean[j] << " vs " << authors;
    }
    ++checked;
  }
  EXPECT_EQ(checked, 8);
}

}  // namespace
}  // namespace clothmpc::learn
