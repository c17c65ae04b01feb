// Stop safely, keep the record (docs/reliability.md, "Stop safely"): `clothmpc run` is sent a
// real SIGINT or SIGTERM mid-run, on the deterministic and on the wall clock. The loop stops at
// its next step, commands the robot to hold its actual pose (the bag shows that command), writes
// log.csv, kpis.json ("interrupted": true) and run.bag for the steps done, and exits 130 / 143.
// A second signal ends the process at once, by the signal, with nothing written.
//
// The run is made slow by solver/sleepy (every solve sleeps), so that it is certainly mid-run
// when the signal comes; the signal is sent once the run has printed its header, which it does
// after installing the handlers. No assertion depends on how long anything took.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli_runner.h"
#include "clothmpc/rosbag_io/bag.h"
#include "clothmpc/ros_msgs/topics.h"

extern char** environ;

namespace clothmpc::testing {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using ::testing::HasSubstr;

const std::string kSource = CLOTHMPC_SOURCE_DIR;

// A started `clothmpc run`, its stdout and stderr in files.
struct Child {
  pid_t pid = -1;
  fs::path out, err;
};

// `own_group`: the child leads a process group of its own, as a shell makes a foreground job
// (a terminal's Ctrl-C is sent to the whole group).
Child Start(const std::vector<std::string>& args, const fs::path& dir, bool own_group = false) {
  Child c;
  c.out = dir / "stdout.txt";
  c.err = dir / "stderr.txt";
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 1, c.out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&fa, 2, c.err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  std::vector<std::string> all = {CLOTHMPC_BIN};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  if (own_group) {
    posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP);
    posix_spawnattr_setpgroup(&attr, 0);
  }
  EXPECT_EQ(posix_spawn(&c.pid, CLOTHMPC_BIN, &fa, &attr, argv.data(), environ), 0);
  posix_spawn_file_actions_destroy(&fa);
  posix_spawnattr_destroy(&attr);
  return c;
}

// Waits until `file` contains `text`; false if the child ended first (or after a minute, which
// no case here comes near: it only keeps a broken build from hanging the suite).
bool WaitFor(const Child& c, const fs::path& file, const std::string& text) {
  for (int i = 0; i < 6000; ++i) {
    if (ReadFile(file).find(text) != std::string::npos) return true;
    int status = 0;
    if (::waitpid(c.pid, &status, WNOHANG) == c.pid) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

int Wait(const Child& c) {
  int status = 0;
  EXPECT_EQ(::waitpid(c.pid, &status, 0), c.pid);
  return status;
}

fs::path Config(const fs::path& dir, const std::string& clock, double sleep_s, bool wam) {
  json c = {{"extends", kSource + "/configs/sim_lin.json"},
            {"clock", clock},
            {"plugin_path", {CLOTHMPC_TEST_PLUGIN_DIR}},
            {"solver", {{"plugin", "solver/sleepy"}, {"sleep_s", sleep_s}, {"announce", true}}},
            {"output", {{"rosbag", true}}}};
  if (wam) c["robot"] = {{"plugin", "robot/wam_sim"}};
  const fs::path p = dir / "c.json";
  WriteFile(p, c.dump(2));
  return p;
}

size_t DataRows(const fs::path& csv) {
  const std::string s = ReadFile(csv);
  return s.empty() ? 0 : static_cast<size_t>(std::count(s.begin(), s.end(), '\n')) - 1;
}

json Position(const json& pose_message) {
  const json& p = pose_message.contains("pose") ? pose_message["pose"]["position"] : pose_message["position"];
  return json::array({p["x"], p["y"], p["z"]});
}

struct Case {
  std::string clock;
  int signal;
  bool wam;
};

class Interrupt : public ::testing::TestWithParam<Case> {};

TEST_P(Interrupt, StopsAtTheNextStepHoldsTheRobotAndKeepsTheRecord) {
  const Case& k = GetParam();
  const fs::path dir = FreshDir("interrupt_" + k.clock + std::to_string(k.signal));
  const fs::path out = dir / "out";
  // At 20 ms a solve sim_lin's run would take tens of seconds; the signal comes at once.
  const Child c = Start({"run", Config(dir, k.clock, 0.02, k.wam).string(), "--out", out.string()}, dir);
  ASSERT_TRUE(WaitFor(c, c.out, "clothmpc run ")) << ReadFile(c.err);
  ASSERT_EQ(::kill(c.pid, k.signal), 0);
  const int status = Wait(c);
  ASSERT_TRUE(WIFEXITED(status)) << "ended by signal " << WTERMSIG(status) << "\n" << ReadFile(c.err);
  EXPECT_EQ(WEXITSTATUS(status), 128 + k.signal) << ReadFile(c.err);
  const std::string name = k.signal == SIGINT ? "SIGINT" : "SIGTERM";
  EXPECT_THAT(ReadFile(c.err), HasSubstr("clothmpc: " + name + ": stopping at the next control step"));
  EXPECT_THAT(ReadFile(c.err), HasSubstr("clothmpc run: stopped by " + name + " after "));

  const json kpis = ReadJson(out / "kpis.json");
  EXPECT_EQ(kpis["interrupted"], true);
  EXPECT_EQ(kpis["interrupted_by"], name);
  const int steps = kpis["steps"].get<int>();
  EXPECT_LT(steps, kpis["steps_planned"].get<int>());
  EXPECT_EQ(DataRows(out / "log.csv"), static_cast<size_t>(steps));
  EXPECT_TRUE(std::isfinite(kpis["kpi1_m"].get<double>()));
  EXPECT_TRUE(fs::exists(out / "config.resolved.json"));

  // The bag: one desired TCP pose per step done, then the hold, at the actual TCP's position.
  ASSERT_TRUE(fs::exists(out / "run.bag"));
  const rosbag_io::BagReader bag(out / "run.bag");
  const std::vector<rosbag_io::BagMessage> desired = bag.Read(ros_msgs::kDesiredTcpTopic);
  const std::vector<rosbag_io::BagMessage> actual = bag.Read(ros_msgs::kActualTcpTopic);
  ASSERT_EQ(desired.size(), static_cast<size_t>(steps) + 1);
  ASSERT_EQ(actual.size(), static_cast<size_t>(steps));
  if (steps > 0) {
    const json hold = Position(desired.back().value), last = Position(actual.back().value);
    for (int i = 0; i < 3; ++i) EXPECT_DOUBLE_EQ(hold[i].get<double>(), last[i].get<double>()) << "axis " << i;
  }
  fs::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(Clocks, Interrupt,
                         ::testing::Values(Case{"deterministic", SIGINT, false}, Case{"deterministic", SIGTERM, true},
                                           Case{"wall", SIGTERM, false}, Case{"wall", SIGINT, true}),
                         [](const ::testing::TestParamInfo<Case>& i) {
                           return i.param.clock + (i.param.signal == SIGINT ? "_sigint" : "_sigterm") +
                                  (i.param.wam ? "_wam_sim" : "_ideal");
                         });

TEST(Interrupt, ASecondSignalEndsTheRunAtOnceWithNothingWritten) {
  const fs::path dir = FreshDir("interrupt_twice");
  const fs::path out = dir / "out";
  // Each solve sleeps 30 s on the deterministic clock, where the loop looks at the signal only
  // between steps: the second signal, sent as soon as the first was taken, comes while the first
  // solve still sleeps, and only the default action can end the process then.
  const Child c = Start({"run", Config(dir, "deterministic", 30.0, false).string(), "--out", out.string()}, dir);
  ASSERT_TRUE(WaitFor(c, c.err, "solver/sleepy: sleeping")) << ReadFile(c.err);  // the first solve has begun
  ASSERT_EQ(::kill(c.pid, SIGINT), 0);
  // The first is taken (two signals sent at once would be merged into one by the kernel).
  ASSERT_TRUE(WaitFor(c, c.err, "clothmpc: SIGINT: stopping at the next control step")) << ReadFile(c.err);
  ASSERT_EQ(::kill(c.pid, SIGINT), 0);
  const int status = Wait(c);
  ASSERT_TRUE(WIFSIGNALED(status)) << "exit status " << WEXITSTATUS(status) << "\n" << ReadFile(c.err);
  EXPECT_EQ(WTERMSIG(status), SIGINT);
  EXPECT_FALSE(fs::exists(out / "kpis.json"));
  EXPECT_FALSE(fs::exists(out / "run.bag"));
  fs::remove_all(dir);
}

// Ctrl-C on a sweep: the terminal sends SIGINT to its foreground process group. The sweep keeps
// the default action and ends by the signal; its runs lead groups of their own, so the signal
// does not reach them (none writes an interrupted kpis.json), and they die with the sweep
// (PR_SET_PDEATHSIG). Started again, the sweep resumes as after a kill and finishes every run.
TEST(Interrupt, ASweepStoppedByCtrlCResumesAsAfterAKill) {
  const fs::path dir = FreshDir("interrupt_sweep");
  const fs::path out = dir / "out";
  json m = {{"format", "clothmpc-sweep/1"},
            {"base", kSource + "/configs/sim_lin.json"},
            {"set", {{"/reference/trajectory", kSource + "/configs/sweeps/short_traj.json"},
                     {"/plugin_path", {CLOTHMPC_TEST_PLUGIN_DIR}},
                     {"/solver", {{"plugin", "solver/sleepy"}, {"sleep_s", 0.01}}}}},
            {"axes", {{{"pointer", "/controller/horizon_steps"}, {"values", {5, 6, 7, 8}}}}}};
  WriteFile(dir / "m.json", m.dump(2));
  // Its own process group, as a shell gives a foreground job.
  const Child c = Start({"sweep", (dir / "m.json").string(), "--out", out.string(), "-j", "2"}, dir, true);
  // Once the first runs have started (their point.json is written just before), Ctrl-C.
  bool started = false;
  for (int i = 0; i < 6000 && !started; ++i) {
    std::error_code ec;
    if (fs::is_directory(out / "runs", ec)) {
      for (const auto& e : fs::directory_iterator(out / "runs", ec)) started = started || fs::exists(e.path() / "point.json");
    }
    if (!started) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_TRUE(started) << ReadFile(c.err);
  ASSERT_EQ(::kill(-c.pid, SIGINT), 0);  // the whole group, as the terminal does
  const int status = Wait(c);
  ASSERT_TRUE(WIFSIGNALED(status)) << "exit status " << WEXITSTATUS(status) << "\n" << ReadFile(c.err);
  EXPECT_EQ(WTERMSIG(status), SIGINT);
  // No run saw the signal: none wrote an interrupted record (a finished one may be there).
  for (const auto& e : fs::directory_iterator(out / "runs")) {
    if (fs::exists(e.path() / "kpis.json")) {
      EXPECT_FALSE(ReadJson(e.path() / "kpis.json").contains("interrupted")) << e.path();
    }
  }
  const CliResult resumed = RunCli("sweep '" + (dir / "m.json").string() + "' --out '" + out.string() + "' -j 2");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  EXPECT_THAT(resumed.out, HasSubstr("4 runs, 4 ok"));
  fs::remove_all(dir);
}

// Learning stops its children as a sweep does: `learn controller`'s rollouts are `clothmpc run`
// processes; Ctrl-C on the learning run's process group ends it by SIGINT, no rollout keeps an
// interrupted record, and the resumed run ends with the result of a run never interrupted.
TEST(Interrupt, LearnControllerStoppedByCtrlCResumesToTheCleanResult) {
  const fs::path dir = FreshDir("interrupt_learn");
  // Trajectory 6's loop per rollout (about 0.2 s each, 3 epochs of 4): the signal comes right
  // after the first rollout starts, long before the last.
  auto args = [&](const fs::path& out) {
    return std::vector<std::string>{"learn", "controller", kSource + "/configs/paper/learn_ctrl/W3_RwdE_Qk_Du.json", "--quiet",
                                    "--set", "/epochs=3", "--set", "/samples=4", "--out", out.string(), "-j", "2"};
  };
  std::string clean_cmd;
  for (const std::string& a : args(dir / "clean")) clean_cmd += "'" + a + "' ";
  const CliResult clean = RunCli(clean_cmd);
  ASSERT_EQ(clean.exit_code, 0) << clean.err;
  const fs::path out = dir / "stopped";
  const Child c = Start(args(out), dir, true);
  // Once a rollout has started (its worker folder holds a config), Ctrl-C the group.
  bool started = false;
  for (int i = 0; i < 6000 && !started; ++i) {
    std::error_code ec;
    for (const auto& e : fs::recursive_directory_iterator(out / "rollouts", ec)) {
      started = started || e.path().extension() == ".json";
    }
    if (!started) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_TRUE(started) << ReadFile(c.err);
  ASSERT_EQ(::kill(-c.pid, SIGINT), 0);
  const int status = Wait(c);
  ASSERT_TRUE(WIFSIGNALED(status)) << "exit status " << WEXITSTATUS(status) << "\n" << ReadFile(c.err);
  EXPECT_EQ(WTERMSIG(status), SIGINT);
  EXPECT_FALSE(fs::exists(out / "result.json"));
  std::error_code ec;
  for (const auto& e : fs::recursive_directory_iterator(out, ec)) {
    if (e.path().filename() == "kpis.json") {
      EXPECT_FALSE(ReadJson(e.path()).contains("interrupted")) << e.path();
    }
  }
  std::string resume_cmd;
  for (const std::string& a : args(out)) resume_cmd += "'" + a + "' ";
  const CliResult resumed = RunCli(resume_cmd);
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  const json a = ReadJson(dir / "clean" / "result.json"), b = ReadJson(out / "result.json");
  for (const char* key : {"theta", "reward", "kpi1_mm", "r_over_q", "rollouts"}) EXPECT_EQ(a[key], b[key]) << key;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace clothmpc::testing
