// The authors' recorded open-loop rewards (data pack model/LearntMdl_Data.csv: one learned θ
// and its final reward per experiment set, trajectory, trial, Ts and mesh sizes) reproduced by
// importing the same recording with the authors' processing and replaying the same θ
// (docs/method.md §4.2, §6).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <set>
#include <sstream>

#include "clothmpc/common/csv.h"
#include "clothmpc/loader/components.h"
#include "clothmpc/loader/registry.h"
#include "clothmpc/recording/pack_import.h"
#include "clothmpc/runner/replay.h"

namespace clothmpc {
namespace {

namespace fs = std::filesystem;

fs::path DataPack() {
  if (const char* env = std::getenv("CLOTHMPC_DATA")) return env;
  return fs::path(CLOTHMPC_SOURCE_DIR) / ".." / "shared" / "data";
}

struct Row {
  int set, traj, trial, n_som, n_com;
  double ts, reward;
  double theta[7];
};

std::vector<Row> RowsInThePack() {
  std::vector<Row> rows;
  std::ifstream in(DataPack() / "model" / "LearntMdl_Data.csv");
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ls(line);
    for (std::string s; std::getline(ls, s, ',');) f.push_back(s);
    Row r{};
    r.set = std::stoi(f[0]);
    // Sets 3-10 are the real-cloth sessions; 3-5 are 2021-05-27, 6-10 are 2021-06-23.
    if (r.set < 3 || r.set > 10) continue;
    r.traj = std::stoi(f[3]);
    r.trial = std::stoi(f[4]);
    r.ts = std::stod(f[5]);
    r.n_som = std::stoi(f[6]);
    r.n_com = std::stoi(f[7]);
    for (int i = 0; i < 7; ++i) r.theta[i] = std::stod(f[13 + i]);
    r.reward = std::stod(f[20]);
    rows.push_back(r);
  }
  return rows;
}

// The recording a row was learned on: its session and its native vision size.
fs::path MeshFile(const Row& r) {
  const bool valid = r.set <= 5;
  const int native = valid ? 10 : (r.set == 6 || r.set == 8 ? 13 : (r.set == 7 || r.set == 9 ? 7 : 4));
  return DataPack() / "cloth_id" / (valid ? "valid_2021_05_27" : "train_2021_06_23") /
         ("n" + std::to_string(native) + "_traj" + std::to_string(r.traj) + "_" + std::to_string(r.trial) + "_mesh.csv");
}

double ReplayReward(const loader::Registry& registry, const Row& r) {
  const fs::path mesh = MeshFile(r);
  const recording::Recording raw = recording::ReadPackMesh(mesh);
  recording::PackProcessing steps;  // the first recipe: three-tap smoothing, no outliers
  steps.resample_ts_s = r.ts;
  if (r.n_som != raw.grid.n_rows) steps.resize_n = r.n_som;
  const recording::Recording rec = recording::Process(
      raw, recording::ReadCameraPose(recording::CameraPoseFileFor(mesh, raw.grid.n_rows)), steps);
  const nlohmann::json entry = {{"plugin", "model/linear_com"},
                                {"n_rows", r.n_com},
                                {"local_frame", false},
                                {"stiffness_n_per_m", {r.theta[0], r.theta[1], r.theta[2]}},
                                {"damping_n_s_per_m", {r.theta[3], r.theta[4], r.theta[5]}},
                                {"delta_l0z_m", r.theta[6]}};
  auto model = loader::Create<loader::ModelComponent>(registry, CLOTHMPC_KIND_MODEL, entry, {{"ts_s", r.ts}});
  return runner::Replay(*model, rec).reward;
}

TEST(LearntRewards, ReplayReproducesTheAuthorsRewards) {
  ASSERT_TRUE(fs::exists(DataPack() / "model" / "LearntMdl_Data.csv"))
      << "the authors' data pack is missing (looked at " << DataPack() << ")";
  loader::Registry registry;
  registry.Scan(loader::SearchPath());
  const std::vector<Row> rows = RowsInThePack();
  // The 2021-05-27 rows that the first recipe does not reproduce within 5 %. docs/method.md §6:
  // that session was processed with other settings, not found (set 3: 42-66 % off; set 4:
  // 0.5-7 %, up to 37 % on trajectories 10 and 11; set 5: 7 of 9 exact). Set 5 traj 8 trial 2
  // at 20 ms: that θ makes the linear model diverge (both rewards about -2e31).
  const std::set<std::string> known = {"3/8/1/0.01", "3/8/2/0.01", "3/8/2/0.015", "3/8/2/0.02",
                                        "4/8/2/0.02", "4/9/1/0.01", "4/10/1/0.01", "4/11/1/0.01",
                                        "5/8/2/0.02", "5/10/1/0.01", "5/11/1/0.01"};
  int rows_tried = 0, rows_0623 = 0;
  std::set<std::string> off;
  std::ostringstream table;
  table << "set traj trial Ts nSOM nCOM authors ours rel\n";
  for (const Row& r : rows) {
    if (!fs::exists(MeshFile(r))) continue;  // the recording is not in the pack
    ++rows_tried;
    const double ours = ReplayReward(registry, r);
    const double rel = std::abs(ours - r.reward) / std::abs(r.reward);
    std::ostringstream key;
    key << r.set << "/" << r.traj << "/" << r.trial << "/" << r.ts;
    if (rel > 0.05) off.insert(key.str());
    if (r.set >= 6) {
      ++rows_0623;
      // The training session: every row within 5 % (measured: at most 1.7 %).
      EXPECT_LE(rel, 0.05) << key.str() << ": authors " << r.reward << ", ours " << ours;
    }
    table << r.set << " " << r.traj << " " << r.trial << " " << r.ts << " " << r.n_som << " " << r.n_com
          << " " << r.reward << " " << ours << " " << rel << "\n";
  }
  std::cout << table.str();
  EXPECT_EQ(rows_0623, 61);  // docs/method.md §6: 61 rows of the 2021-06-23 recordings
  EXPECT_GT(rows_tried, 80);
  EXPECT_EQ(off, known) << "the set of rows outside 5 % changed";
}

}  // namespace
}  // namespace clothmpc
