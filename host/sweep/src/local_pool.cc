#include "clothmpc/sweep/local_pool.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <map>
#include <system_error>
#include <thread>

#include "clothmpc/common/atomic_file.h"
#include "clothmpc/common/error.h"
#include "clothmpc/common/paths.h"
#include "clothmpc/runner/child_process.h"
#include "io.h"
#include "clothmpc/sweep/results.h"

namespace clothmpc::sweep {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

struct Child {
  size_t run = 0;  // index into the pool's runs
  Clock::time_point start;
  bool timed_out = false;
};

std::vector<std::string> RunCommand(const fs::path& exe, const fs::path& folder) {
  return {exe.string(), "run", (folder / "run.config.json").string(), "--out", folder.string(), "-q"};
}

// A killed sweep takes its runs with it (SpawnSelf), so a resume never races a stray run.
pid_t Launch(const fs::path& exe, const fs::path& folder) {
  return runner::SpawnSelf(RunCommand(exe, folder), folder / "stderr.txt");
}

std::string Reason(int status, bool timed_out, double time_limit_s) {
  if (timed_out) return "killed after the time limit of " + json(time_limit_s).dump() + " s";
  if (WIFSIGNALED(status)) {
    return "killed by signal " + std::to_string(WTERMSIG(status)) + " (" + strsignal(WTERMSIG(status)) + ")";
  }
  if (WEXITSTATUS(status) == 0) return "exited 0 without writing kpis.json";
  return "exit status " + std::to_string(WEXITSTATUS(status));
}

// failed.json: why the run did not finish and the tail of its stderr.
std::string RecordFailure(const fs::path& exe, const PoolRun& r, int status, const Child& c, double wall,
                          double time_limit_s) {
  json f = {{"hash", r.hash}, {"point", r.point}, {"seed", r.seed}, {"wall_time_s", wall},
            {"command", RunCommand(exe, r.folder)}};
  f["exit_status"] = WIFEXITED(status) ? json(WEXITSTATUS(status)) : json();
  f["signal"] = WIFSIGNALED(status) ? json(WTERMSIG(status)) : json();
  f["timed_out"] = c.timed_out;
  if (c.timed_out) f["time_limit_s"] = time_limit_s;
  const std::string why = Reason(status, c.timed_out, time_limit_s);
  f["reason"] = why;
  f["stderr_tail"] = Tail(r.folder / "stderr.txt", 4000, 20);
  WriteFileAtomically(r.folder / "failed.json", f.dump(2) + "\n");
  return why;
}

}  // namespace

PoolRun ToPoolRun(const Run& r) { return {r.index, r.hash, r.point, r.seed, r.folder}; }

void PrepareRunFolder(const Run& r) {
  std::error_code ec;
  fs::create_directories(r.folder, ec);
  if (ec) throw RuntimeError(r.folder.string() + ": cannot create the run folder (" + ec.message() + ")");
  fs::remove(r.folder / "failed.json", ec);
  RemoveStaleTemporaries(r.folder);  // left by a sweep killed mid-write; no run writes here now
  json point = {{"index", r.index}, {"hash", r.hash}, {"axes", r.point}, {"seed", r.seed},
                {"repetition", r.repetition}};
  WriteFileAtomically(r.folder / "point.json", point.dump(2) + "\n");
  WriteFileAtomically(r.folder / "run.config.json", r.config.dump(2) + "\n");
}

PoolCounts RunPool(const std::vector<PoolRun>& runs, const PoolOptions& o,
                   const std::function<void(const PoolRun&)>& before_launch,
                   const std::function<void()>& after_each) {
  const fs::path exe = ThisExecutable();
  const bool tty = ::isatty(2);
  const auto t0 = Clock::now();
  std::map<pid_t, Child> running;
  size_t next = 0;
  PoolCounts n;
  auto last_progress = Clock::time_point();
  auto progress = [&](bool force) {
    const auto now = Clock::now();
    // On a terminal one line redrawn 4 times a second; in a log one line per finished run.
    if (!o.progress || (!force && (!tty || now - last_progress < std::chrono::milliseconds(250)))) return;
    last_progress = now;
    const double elapsed = std::chrono::duration<double>(now - t0).count();
    const int ended = n.finished + n.failed;
    const int remaining = static_cast<int>(runs.size()) - ended;
    std::string eta = "?";
    if (ended > 0) eta = Duration(elapsed / ended * remaining);
    if (remaining == 0) eta = "0:00";
    char line[256];
    std::snprintf(line, sizeof line, "sweep %s: %d/%d done, %d failed, %d running, %s elapsed, ETA %s",
                  o.name.c_str(), o.skipped + ended, o.total, n.failed, static_cast<int>(running.size()),
                  Duration(elapsed).c_str(), eta.c_str());
    if (tty) {
      std::fprintf(stderr, "\r\033[K%s", line);
    } else {
      std::fprintf(stderr, "%s\n", line);
    }
  };

  while (next < runs.size() || !running.empty()) {
    while (next < runs.size() && static_cast<int>(running.size()) < o.jobs) {
      const PoolRun& r = runs[next];
      before_launch(r);
      std::error_code ec;
      fs::remove(r.folder / "failed.json", ec);  // a requeued Slurm task may find its last one
      running[Launch(exe, r.folder)] = Child{next++, Clock::now(), false};
      progress(false);
    }
    int status = 0;
    const pid_t pid = ::waitpid(-1, &status, WNOHANG);
    if (pid > 0 && running.count(pid)) {
      const Child c = running[pid];
      running.erase(pid);
      const PoolRun& r = runs[c.run];
      const double wall = std::chrono::duration<double>(Clock::now() - c.start).count();
      std::error_code ec;
      if (WIFEXITED(status) && WEXITSTATUS(status) == 0 && fs::is_regular_file(r.folder / "kpis.json", ec)) {
        ++n.finished;
      } else {
        ++n.failed;
        const std::string why = RecordFailure(exe, r, status, c, wall, o.time_limit_s);
        if (tty && o.progress) std::fprintf(stderr, "\r\033[K");
        std::fprintf(stderr, "sweep %s: run %d (%s) failed: %s\n", o.name.c_str(), r.index + 1, r.hash.c_str(),
                     why.c_str());
      }
      after_each();
      progress(true);
      continue;
    }
    if (pid < 0 && errno != EINTR && errno != ECHILD) {
      throw RuntimeError(std::string("waitpid failed: ") + std::strerror(errno));
    }
    if (o.time_limit_s > 0) {
      const auto now = Clock::now();
      for (auto& [cpid, c] : running) {
        if (!c.timed_out && std::chrono::duration<double>(now - c.start).count() > o.time_limit_s) {
          c.timed_out = true;
          ::kill(cpid, SIGKILL);
        }
      }
    }
    progress(false);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  if (tty && o.progress) std::fprintf(stderr, "\r\033[K");
  return n;
}

int RunLocal(const Matrix& m, const std::vector<Run>& runs, const fs::path& out, const Options& o) {
  const int total = static_cast<int>(runs.size());
  WriteSweepFolder(out, m, runs);
  std::vector<PoolRun> todo;
  std::map<int, const Run*> by_index;
  for (const Run& r : runs) {
    if (Finished(r)) continue;
    todo.push_back(ToPoolRun(r));
    by_index[r.index] = &r;
  }
  const int skipped = total - static_cast<int>(todo.size());
  WriteResults(out, m, runs);
  if (skipped > 0) {
    std::fprintf(stderr, "sweep %s: %d of %d runs already finished in %s (skipped)\n", m.name.c_str(), skipped,
                 total, out.string().c_str());
  }
  const auto t0 = Clock::now();
  const PoolOptions po{m.name, o.jobs, o.time_limit_s, true, total, skipped};
  RunPool(todo, po, [&](const PoolRun& r) { PrepareRunFolder(*by_index.at(r.index)); },
          [&]() { WriteResults(out, m, runs); });
  WriteResults(out, m, runs);
  int failed_total = 0;
  for (const Run& r : runs) failed_total += Finished(r) ? 0 : 1;
  const double elapsed = std::chrono::duration<double>(Clock::now() - t0).count();
  std::printf("sweep %s: %d runs, %d ok (%d skipped as finished), %d failed, %.1f s at -j %d\n"
              "  wrote %s/{matrix.resolved.json, results.csv, runs/}\n",
              m.name.c_str(), total, total - failed_total, skipped, failed_total, elapsed, o.jobs,
              out.string().c_str());
  if (failed_total > 0) {
    std::fprintf(stderr,
                 "sweep %s: %d of %d runs failed; see %s/runs/<hash>/failed.json (rerun with the same command)\n",
                 m.name.c_str(), failed_total, total, out.string().c_str());
    return 1;
  }
  return 0;
}

}  // namespace clothmpc::sweep
