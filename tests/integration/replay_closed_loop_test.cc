// `clothmpc replay-closed-loop` on one of the authors' real closed-loop runs (data pack): the
// project's controller and B-SOM fed the recorded vision stream, beside the recorded u_TCP.
#include <gtest/gtest.h>

#include <filesystem>
#include <sstream>

#include "cli_runner.h"

namespace clothmpc::testing {
namespace {

namespace fs = std::filesystem;

const fs::path kRun = fs::path("closed_loop") / "session_2021_07_14" / "cl10_traj12_ts25_hp20_feedback_w10";

int Lines(const std::string& text) { return static_cast<int>(std::count(text.begin(), text.end(), '\n')); }

TEST(ReplayClosedLoop, TheControllerOnARealRunCommandsWhatTheAuthorsNodeCommanded) {
  ASSERT_TRUE(fs::exists(DataPack() / kRun / "u_tcp.csv"))
      << "the authors' data pack is missing (looked at " << DataPack() << "); this test did not run";
  const fs::path out = FreshDir("replay_cl");
  // solver/sqp: Ipopt's commands to 1e-3 relative here, 30x faster (README, Learning the controller).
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
}

TEST(ReplayClosedLoop, ARunThatIsNotInTheIndexListsTheKnownOnes) {
  const CliResult r = RunCli("replay-closed-loop /tmp/not_a_run");
  if (!fs::exists(DataPack() / "closed_loop" / "index.csv")) {
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_NE(r.err.find("data pack is not found"), std::string::npos) << r.err;
    return;
  }
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("not a run of the data pack's closed_loop/index.csv; known runs:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("session_2021_07_14/cl8_traj10_ts20_hp25_feedback_w20"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace clothmpc::testing
