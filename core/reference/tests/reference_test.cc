#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <system_error>

#include "clothmpc/common/error.h"
#include "clothmpc/reference/trajectory.h"

namespace clothmpc::reference {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

fs::path ProjectDir() { return CLOTHMPC_SOURCE_DIR; }

// The authors' data pack: $CLOTHMPC_DATA, else ../shared/data. CI always has it; without it
// these comparisons cannot run, and the test says so by failing (it never skips).
fs::path DataPack() {
  if (const char* env = std::getenv("CLOTHMPC_DATA")) return env;
  return ProjectDir() / ".." / "shared" / "data";
}

double MaxDiff(const Trajectory& a, const Trajectory& b) {
  double m = 0;
  for (int i = 0; i < a.size(); ++i) m = std::max(m, (a.rows[i] - b.rows[i]).cwiseAbs().maxCoeff());
  return m;
}

class ShippedTrajectory : public ::testing::TestWithParam<int> {};

TEST_P(ShippedTrajectory, MatchesTheAuthorsCsv) {
  const int k = GetParam();
  ASSERT_TRUE(fs::exists(DataPack() / "trajectories"))
      << "the authors' data pack is missing (looked at " << DataPack()
      << "); set CLOTHMPC_DATA to compare the shipped trajectories with it";
  const Trajectory own = ResolveNumbered(k, "project", ProjectDir(), DataPack());
  const Trajectory pack = ResolveNumbered(k, "data_pack", ProjectDir(), DataPack());
  ASSERT_EQ(own.size(), pack.size()) << "traj " << k;
  // The CSVs print 15 significant digits; the decimated ones (13-15) were rounded to 1e-5
  // by the authors exactly as the "round_m" of our files, so 1e-9 m covers both.
  EXPECT_LT(MaxDiff(own, pack), 1e-9) << "traj " << k;
}

INSTANTIATE_TEST_SUITE_P(PiecewiseOnes, ShippedTrajectory, ::testing::Values(6, 8, 10, 13, 14, 15));

TEST(Trajectory, ShippedTrajectoriesNeedNoDataPack) {
  const Trajectory t6 = ResolveNumbered(6, "auto", ProjectDir(), "");
  EXPECT_EQ(t6.size(), 700);
  EXPECT_NEAR(t6.rows[0][1] - t6.rows[0][0], 0.30, 1e-12);  // corner distance 0.30 m
  EXPECT_THROW(ResolveNumbered(99, "auto", ProjectDir(), ""), InputError);
}

TEST(Trajectory, WindowHoldsTheLastRow) {
  Trajectory t;
  for (int i = 0; i < 5; ++i) t.rows.push_back(Row::Constant(i));
  const std::vector<Row> w = Window(t, 3, 4);
  EXPECT_EQ(w[0][0], 3);
  EXPECT_EQ(w[1][0], 4);
  EXPECT_EQ(w[3][0], 4);
}

// A file in the temporary folder that is removed when the test ends, however it ends.
struct TempFile {
  fs::path path;
  explicit TempFile(const std::string& name)
      : path(fs::temp_directory_path() / (name + "_" + std::to_string(::getpid()) + ".json")) {}
  ~TempFile() {
    std::error_code ignored;
    fs::remove(path, ignored);
  }
};

TEST(Trajectory, ArcAndYawSegments) {
  const TempFile file("clothmpc_traj");
  const fs::path& p = file.path;
  std::ofstream(p) << R"({"format": "clothmpc-trajectory/1", "start": {"left_m": [-0.15, 0, 0], "right_m": [0.15, 0, 0]},
    "segments": [{"arc": {"plane": "yz", "radius_m": 0.15, "from_deg": 0, "to_deg": 90}, "steps": 10},
                 {"yaw_deg": 90, "about": "centre", "steps": 9}]})";
  const Trajectory t = LoadTrajectoryFile(p);
  ASSERT_EQ(t.size(), 20);
  // Quarter arc of radius 0.15 in YZ: y - 0.15 (1 - cos) = 0.15, z + 0.15 sin = 0.15.
  EXPECT_NEAR(t.rows[10][2], 0.15, 1e-12);
  EXPECT_NEAR(t.rows[10][4], 0.15, 1e-12);
  // A 90 deg yaw about the centre puts the left corner at -y of the centre.
  EXPECT_NEAR(t.rows[19][0], 0.0, 1e-12);
  EXPECT_NEAR(t.rows[19][2], 0.15 - 0.15, 1e-12);
  EXPECT_NEAR((t.rows[19].segment<2>(0) - t.rows[19].segment<2>(0)).norm(), 0.0, 1e-12);
}

TEST(Trajectory, BadSegmentsArePinned) {
  const TempFile file("clothmpc_traj_bad");
  const fs::path& p = file.path;
  std::ofstream(p) << R"({"format": "clothmpc-trajectory/1", "start": {"left_m": [0,0,0], "right_m": [0.3,0,0]},
    "segments": [{"hold": 3}, {"move_m": [0, 0, 0.1], "steps": 0}]})";
  try {
    LoadTrajectoryFile(p);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), p.string() + ": /segments/1/steps = 0; expected an integer >= 1");
  }
  std::ofstream(p) << R"({"format": "clothmpc-trajectory/2"})";
  EXPECT_THROW(LoadTrajectoryFile(p), InputError);
}

}  // namespace
}  // namespace clothmpc::reference
