// Nothing lost: a sweep and the two learning runs (`learn model`, `learn controller`) killed
// with SIGKILL at random moments, 20 times each, then resumed: after every kill each file the
// run folder holds parses whole (atomic writes), a finished run is never rerun, and at the end
// the results equal a clean run's. A full disk (RLIMIT_FSIZE on the child) gives one clear
// line and leaves no partial result. Tiny runs (sim_lin with the short trajectory; the tiny
// learning configs of their own tests).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <functional>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "cli_runner.h"

namespace clothmpc::testing {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using ::testing::HasSubstr;
using Clock = std::chrono::steady_clock;

const std::string kSource = CLOTHMPC_SOURCE_DIR;
constexpr int kKills = 20;

// Starts `clothmpc args...` in the source folder (stdout and stderr to `log`), optionally with
// a file-size limit.
pid_t Spawn(const std::vector<std::string>& args, const fs::path& log, rlim_t fsize_limit = RLIM_INFINITY) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    if (::chdir(CLOTHMPC_SOURCE_DIR) != 0) ::_exit(126);
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fd, 1);
    ::dup2(fd, 2);
    if (fsize_limit != RLIM_INFINITY) {
      const rlimit l{fsize_limit, fsize_limit};
      ::setrlimit(RLIMIT_FSIZE, &l);
    }
    std::vector<const char*> argv{CLOTHMPC_BIN};
    for (const std::string& a : args) argv.push_back(a.c_str());
    argv.push_back(nullptr);
    ::execv(CLOTHMPC_BIN, const_cast<char* const*>(argv.data()));
    ::_exit(127);
  }
  return pid;
}

int Wait(pid_t pid) {
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
}

// Runs to the end; returns the exit status.
int RunToEnd(const std::vector<std::string>& args, const fs::path& log) { return Wait(Spawn(args, log)); }

bool IsTemporary(const fs::path& p) { return p.filename().string().find(".tmp.") != std::string::npos; }

// Every non-temporary file under `dir`: JSON parses, CSV has a header and rows of its width.
// Returns the number of files checked.
int ExpectEveryFileWhole(const fs::path& dir) {
  int n = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file() || IsTemporary(e.path())) continue;
    const std::string ext = e.path().extension().string();
    const std::string text = ReadFile(e.path());
    if (ext == ".json") {
      ++n;
      json parsed;
      EXPECT_NO_THROW(parsed = json::parse(text)) << e.path() << " is not whole JSON";
    } else if (ext == ".csv") {
      ++n;
      EXPECT_FALSE(text.empty()) << e.path();
      EXPECT_EQ(text.back(), '\n') << e.path() << " ends mid-row";
      std::istringstream in(text);
      std::string line;
      std::getline(in, line);
      const auto width = std::count(line.begin(), line.end(), ',');
      for (int row = 2; std::getline(in, line); ++row) {
        // RFC 4180 cells of results.csv may quote commas: count only the unquoted ones.
        long commas = 0;
        bool quoted = false;
        for (char c : line) {
          if (c == '"') quoted = !quoted;
          if (c == ',' && !quoted) ++commas;
        }
        EXPECT_EQ(commas, width) << e.path() << ":" << row;
      }
    }
  }
  return n;
}

// A CSV (results.csv, log.csv) without the columns that measure time (they differ between
// any two runs): names with "time" or "kpi2", or ending in "_s" (compute_s; t_s goes too).
std::string DeterministicColumns(const fs::path& csv) {
  std::istringstream in(ReadFile(csv));
  std::vector<std::vector<std::string>> rows;
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> row(1);
    bool quoted = false;
    for (char c : line) {
      if (c == '"') quoted = !quoted;
      if (c == ',' && !quoted) {
        row.emplace_back();
      } else {
        row.back() += c;
      }
    }
    rows.push_back(row);
  }
  std::string out;
  for (const auto& row : rows) {
    for (size_t c = 0; c < row.size(); ++c) {
      const std::string& name = rows[0][c];
      if (name.find("time") != std::string::npos || name.find("kpi2") != std::string::npos || name.find("_s") == name.size() - 2) continue;
      out += row[c] + ",";
    }
    out += "\n";
  }
  return out;
}

// A result without what measures time or tells the run's history (resumed_from_epoch).
json WithoutTiming(json j) {
  if (!j.is_object()) return j;
  json out = json::object();
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string& k = it.key();
    if (k.find("wall") != std::string::npos || k.find("elapsed") != std::string::npos || k == "tau_over_ts" ||
        k == "resumed_from_epoch") {
      continue;
    }
    out[k] = WithoutTiming(it.value());
  }
  return out;
}

// What a kill loop needs of one kind of run.
struct Resumable {
  std::vector<std::string> args;                 ///< the command (the same for every start)
  fs::path out;                                  ///< its folder
  std::function<void()> check;                   ///< after every kill: every file whole, ...
  std::function<int()> progress;                 ///< work saved so far (finished runs, epochs)
  int total = 0;                                 ///< progress of a finished run
  std::function<void()> expect_clean_result;     ///< a finished folder equals the clean run's
};

// The kill loop: kKills starts, each (resuming the folder) killed with SIGKILL at a uniform
// random moment in [0, window), window = 0.6 clean_ms at first, so kills fall while starting
// up, mid-run and while writing. The window follows the machine's load (CI runs this beside
// other tests; the clean run was timed once): a kill before any work was saved widens it by
// 15 % (up to 3 clean_ms), a start that finished before its kill narrows it by 15 %. After every kill the folder is checked; a start that ended by itself (exit 0)
// before its kill is checked against the clean run and the folder removed, so the next cycle
// starts afresh.
// At the end the last folder is run to its end and checked too.
void KillAndResume(const Resumable& r, double clean_ms, unsigned seed) {
  std::mt19937 rng(seed);
  int killed = 0, partial = 0, cycles = 0;
  double window_ms = 0.6 * clean_ms;
  for (int i = 0; i < kKills; ++i) {
    const pid_t pid = Spawn(r.args, r.out.parent_path() / ("kill" + std::to_string(i) + ".log"));
    std::this_thread::sleep_for(std::chrono::microseconds(static_cast<long>(std::uniform_real_distribution<double>(0, window_ms)(rng) * 1000)));
    ::kill(pid, SIGKILL);
    const int status = Wait(pid);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));  // a sweep's runs die with it (PDEATHSIG)
    if (!fs::exists(r.out)) {
      window_ms = std::min(3.0 * clean_ms, 1.15 * window_ms);
      continue;
    }
    r.check();
    const int p = r.progress();
    if (status == -SIGKILL) {
      // Killed, possibly after all the work and before the last file (results.csv).
      ++killed;
      if (p > 0 && p < r.total) ++partial;
      if (p == 0) window_ms = std::min(3.0 * clean_ms, 1.15 * window_ms);
    } else {
      window_ms *= 0.85;
      ASSERT_EQ(status, 0) << ReadFile(r.out.parent_path() / ("kill" + std::to_string(i) + ".log"));
      ++cycles;
      r.expect_clean_result();
      fs::remove_all(r.out);
    }
  }
  ASSERT_EQ(RunToEnd(r.args, r.out.parent_path() / "final.log"), 0) << ReadFile(r.out.parent_path() / "final.log");
  r.check();
  r.expect_clean_result();
  // The loop tested something: most starts died mid-run, several after saving work.
  EXPECT_GE(killed, kKills / 2) << cycles << " cycles finished";
  EXPECT_GE(partial, 3) << killed << " kills";
  ::testing::Test::RecordProperty("kills_mid_run", killed);
  ::testing::Test::RecordProperty("kills_after_saved_work", partial);
  ::testing::Test::RecordProperty("cycles_finished_in_the_loop", cycles);
}

double Ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

TEST(KillAndResume, SweepKilledTwentyTimesEndsWithTheCleanResults) {
  const fs::path dir = FreshDir("resume_sweep");
  const json m = {{"format", "clothmpc-sweep/1"},
                  {"base", kSource + "/configs/sim_lin.json"},
                  {"set", {{"/reference/trajectory", kSource + "/configs/sweeps/short_traj.json"}, {"/solver", {{"plugin", "solver/sqp"}}}}},
                  {"axes", {{{"pointer", "/controller/horizon_steps"}, {"values", {4, 5, 6, 7, 8, 9, 10, 11}}}}}};
  WriteFile(dir / "m.json", m.dump(2));
  const auto args = [&](const fs::path& out) {
    return std::vector<std::string>{"sweep", (dir / "m.json").string(), "--out", out.string(), "-j", "2"};
  };
  const auto t0 = Clock::now();
  ASSERT_EQ(RunToEnd(args(dir / "clean"), dir / "clean.log"), 0) << ReadFile(dir / "clean.log");
  const double clean_ms = Ms(Clock::now() - t0);

  const fs::path out = dir / "killed";
  std::map<std::string, fs::file_time_type> done;
  Resumable r;
  r.args = args(out);
  r.out = out;
  r.total = 8;
  r.progress = [&] { return static_cast<int>(FinishedRuns(out).size()); };
  r.check = [&] {
    ExpectEveryFileWhole(out);
    const auto now = FinishedRuns(out);
    for (const auto& [hash, t] : done) {
      ASSERT_TRUE(now.count(hash)) << hash << " was finished and is gone";
      EXPECT_EQ(now.at(hash), t) << hash << " was rerun";
    }
    done = now;
  };
  r.expect_clean_result = [&] {
    EXPECT_EQ(FinishedRuns(out).size(), 8u);
    EXPECT_GT(ExpectEveryFileWhole(out), 8 * 4);
    // The temporary files of writes the kills cut short are gone once the sweep has resumed.
    for (const auto& e : fs::recursive_directory_iterator(out)) EXPECT_FALSE(IsTemporary(e.path())) << e.path();
    // results.csv is rebuilt from the run folders: the clean run's rows, timing aside.
    EXPECT_EQ(DeterministicColumns(out / "results.csv"), DeterministicColumns(dir / "clean" / "results.csv"));
    for (const auto& [hash, t] : FinishedRuns(dir / "clean")) {
      EXPECT_EQ(DeterministicColumns(out / "runs" / hash / "log.csv"), DeterministicColumns(dir / "clean" / "runs" / hash / "log.csv"))
          << hash;
    }
    done.clear();
  };
  KillAndResume(r, clean_ms, 1);
}

// The epoch files of a learning run (REPS checkpoints): each complete epoch's files parse; at
// the end they and result.json equal a clean run's (the resume continues from the same numbers).
void LearnKillLoop(const std::string& what, const std::vector<std::string>& tiny, const std::string& name) {
  const fs::path dir = FreshDir("resume_" + name);
  auto args = [&](const fs::path& out) {
    std::vector<std::string> a{"learn", what};
    a.insert(a.end(), tiny.begin(), tiny.end());
    a.insert(a.end(), {"--out", out.string(), "-j", "2"});
    return a;
  };
  const auto t0 = Clock::now();
  ASSERT_EQ(RunToEnd(args(dir / "clean"), dir / "clean.log"), 0) << ReadFile(dir / "clean.log");
  const double clean_ms = Ms(Clock::now() - t0);
  const fs::path out = dir / "killed";
  int epochs = 0;
  for (const auto& e : fs::directory_iterator(dir / "clean" / "epochs")) epochs += e.path().filename().string().find("_samples") != std::string::npos;
  Resumable r;
  r.args = args(out);
  r.out = out;
  r.total = epochs + 1;  // every epoch's samples, then result.json
  r.progress = [&] {
    int n = fs::exists(out / "result.json") ? 1 : 0;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(out / "epochs", ec)) n += e.path().filename().string().find("_samples") != std::string::npos;
    return n;
  };
  r.check = [&] { ExpectEveryFileWhole(out); };
  r.expect_clean_result = [&] {
    for (const auto& e : fs::directory_iterator(dir / "clean" / "epochs")) {
      EXPECT_EQ(DeterministicColumns(out / "epochs" / e.path().filename()), DeterministicColumns(e.path())) << e.path().filename();
    }
    EXPECT_EQ(WithoutTiming(ReadJson(out / "result.json")).dump(), WithoutTiming(ReadJson(dir / "clean" / "result.json")).dump());
  };
  KillAndResume(r, clean_ms, 2);
}

TEST(KillAndResume, LearnModelKilledTwentyTimesEndsWithTheCleanResult) {
  ASSERT_TRUE(fs::exists(DataPack() / "cloth_id" / "train_2021_06_23" / "n4_traj8_1_mesh.csv"))
      << "the authors' data pack is missing (looked at " << DataPack() << "); this test did not run";
  // Every training recording and 20 x 20 rollouts (about 0.5 s on the 2-core machine): a
  // run of 0.1 s was mostly the process's start-up, so under CI's load too many kills fell
  // before the first epoch or after the last.
  LearnKillLoop("model", {"configs/learn/linear_com_n4_ts15.json", "--quiet", "--set", "/epochs=20", "--set", "/samples=20"},
                "learn_model");
}

TEST(KillAndResume, LearnControllerKilledTwentyTimesEndsWithTheCleanResult) {
  // The short trajectory instead of trajectory 6: each rollout a 60-step loop.
  LearnKillLoop("controller", {"configs/paper/learn_ctrl/W3_RwdE_Qk_Du.json", "--quiet", "--set", "/epochs=4", "--set", "/samples=4",
                               "--set", "/set={\"/solver/plugin\": \"solver/sqp\", \"/reference/trajectory\": \"" + kSource +
                                            "/configs/sweeps/short_traj.json\"}"},
                "learn_controller");
}

// A full disk: the run's files may not exceed 16 KiB (log.csv of 60 steps is larger). The
// host ignores SIGXFSZ, so the write fails with EFBIG as on a full disk (ENOSPC) and the
// atomic writer reports it: one line naming the file, exit 1, no log.csv, no kpis.json, no
// temporary file left.
TEST(FullDisk, ARunThatCannotWriteSaysWhereAndLeavesNoPartialResult) {
  const fs::path dir = FreshDir("full_disk");
  const fs::path out = dir / "out";
  const int status = Wait(Spawn({"run", kSource + "/configs/sim_lin.json", "--set",
                                 "/reference/trajectory=\"" + kSource + "/configs/sweeps/short_traj.json\"", "--set",
                                 "/solver/plugin=solver/sqp", "--quiet", "--out", out.string()},
                                dir / "log", 16 * 1024));
  const std::string err = ReadFile(dir / "log");
  EXPECT_EQ(status, 1) << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
  EXPECT_THAT(err, HasSubstr((out / "log.csv").string()));
  EXPECT_THAT(err, HasSubstr("File too large; nothing was written"));
  EXPECT_FALSE(fs::exists(out / "log.csv"));
  EXPECT_FALSE(fs::exists(out / "kpis.json")) << "a run without kpis.json is not finished: a sweep reruns it";
  for (const auto& e : fs::directory_iterator(out)) EXPECT_FALSE(IsTemporary(e.path())) << e.path();
  ExpectEveryFileWhole(out);
}

TEST(FullDisk, ASweepOnAFullDiskRecordsTheFailureAndResumesWhenThereIsRoom) {
  const fs::path dir = FreshDir("full_disk_sweep");
  const json m = {{"format", "clothmpc-sweep/1"},
                  {"base", kSource + "/configs/sim_lin.json"},
                  {"set", {{"/reference/trajectory", kSource + "/configs/sweeps/short_traj.json"}, {"/solver", {{"plugin", "solver/sqp"}}}}},
                  {"axes", {{{"pointer", "/controller/horizon_steps"}, {"values", {5, 6}}}}}};
  WriteFile(dir / "m.json", m.dump(2));
  const fs::path out = dir / "out";
  const std::vector<std::string> args{"sweep", (dir / "m.json").string(), "--out", out.string(), "-j", "1"};
  EXPECT_EQ(Wait(Spawn(args, dir / "log", 16 * 1024)), 1) << ReadFile(dir / "log");
  EXPECT_THAT(ReadFile(dir / "log"), HasSubstr("2 of 2 runs failed"));
  EXPECT_TRUE(FinishedRuns(out).empty());
  ExpectEveryFileWhole(out);
  // With room again, the same command finishes both.
  ASSERT_EQ(RunToEnd(args, dir / "log2"), 0) << ReadFile(dir / "log2");
  EXPECT_EQ(FinishedRuns(out).size(), 2u);
}

}  // namespace
}  // namespace clothmpc::testing
