#include "clothmpc/sweep/slurm_backend.h"

#include <fcntl.h>
#include <poll.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <system_error>
#include <thread>

#include "clothmpc/common/atomic_file.h"
#include "clothmpc/common/error.h"
#include "clothmpc/common/paths.h"
#include "io.h"
#include "clothmpc/sweep/local_pool.h"
#include "clothmpc/sweep/results.h"

namespace clothmpc::sweep {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

struct Output {
  int status = -1;  // the wait status
  std::string out;
  std::string err;
};

// Runs argv[0] (searched on PATH) with stdin from /dev/null and captures stdout and stderr.
Output Capture(const std::vector<std::string>& args) {
  std::vector<const char*> argv;
  for (const std::string& a : args) argv.push_back(a.c_str());
  argv.push_back(nullptr);
  int out_pipe[2], err_pipe[2];
  if (::pipe2(out_pipe, O_CLOEXEC) != 0 || ::pipe2(err_pipe, O_CLOEXEC) != 0) {
    throw RuntimeError(std::string("pipe failed: ") + std::strerror(errno));
  }
  const pid_t pid = ::fork();
  if (pid < 0) throw RuntimeError(std::string("fork failed: ") + std::strerror(errno));
  if (pid == 0) {
    const int null_fd = ::open("/dev/null", O_RDONLY);
    if (null_fd >= 0) ::dup2(null_fd, 0);
    ::dup2(out_pipe[1], 1);
    ::dup2(err_pipe[1], 2);
    ::execvp(argv[0], const_cast<char* const*>(argv.data()));
    std::fprintf(stderr, "exec %s failed: %s\n", argv[0], std::strerror(errno));
    ::_exit(127);
  }
  ::close(out_pipe[1]);
  ::close(err_pipe[1]);
  Output r;
  // Both pipes at once: a child that fills one while we block on the other would hang.
  pollfd fds[2] = {{out_pipe[0], POLLIN, 0}, {err_pipe[0], POLLIN, 0}};
  std::string* sinks[2] = {&r.out, &r.err};
  int open_fds = 2;
  while (open_fds > 0) {
    if (::poll(fds, 2, -1) < 0) {
      if (errno == EINTR) continue;
      break;
    }
    for (int i = 0; i < 2; ++i) {
      if (fds[i].fd < 0 || !(fds[i].revents & (POLLIN | POLLHUP | POLLERR))) continue;
      char buf[4096];
      const ssize_t n = ::read(fds[i].fd, buf, sizeof buf);
      if (n > 0) {
        sinks[i]->append(buf, static_cast<size_t>(n));
      } else if (n == 0 || errno != EINTR) {
        ::close(fds[i].fd);
        fds[i].fd = -1;
        --open_fds;
      }
    }
  }
  for (const pollfd& f : fds) {
    if (f.fd >= 0) ::close(f.fd);
  }
  while (::waitpid(pid, &r.status, 0) < 0 && errno == EINTR) {
  }
  return r;
}

bool Succeeded(const Output& o) { return WIFEXITED(o.status) && WEXITSTATUS(o.status) == 0; }

std::string Trimmed(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ' || s.back() == '\r')) s.pop_back();
  for (char& c : s) c = c == '\n' ? ' ' : c;
  return s;
}

std::string ExitText(int status) {
  if (WIFSIGNALED(status)) return "killed by signal " + std::to_string(WTERMSIG(status));
  return "exit status " + std::to_string(WEXITSTATUS(status));
}

// job.sh cannot quote inside #SBATCH lines, and % starts a Slurm filename pattern.
void CheckScriptPath(const std::string& what, const fs::path& p) {
  const std::string s = p.string();
  if (s.find_first_of(" \t\n\r\v\f'\"\\%") == std::string::npos) return;
  throw InputError(what + " = " + json(s).dump() +
                   "; the slurm backend needs a path without spaces, quotes, backslashes or % "
                   "(job.sh's #SBATCH lines cannot quote them)");
}

std::string ReadJobId(const fs::path& out) {
  std::string id = ReadText(out / "slurm" / "job_id");
  id = id.substr(0, id.find_first_not_of("0123456789"));
  return id;
}

// True while squeue lists any task of the job (it lists only pending and running ones). squeue
// forgets a job some minutes after it ended ("Invalid job id specified"): done as well. `ok` is
// false when squeue itself failed (e.g. the controller is unreachable) and the answer unknown.
bool JobListed(const std::string& id, bool& ok, std::string& error) {
  const Output q = Capture({"squeue", "--noheader", "--jobs=" + id, "--format=%i"});
  ok = Succeeded(q) || q.err.find("Invalid job id") != std::string::npos;
  error = Trimmed(q.err);
  return Succeeded(q) && q.out.find_first_not_of(" \n") != std::string::npos;
}

std::string ArraySpec(int k, const Options& o) {
  std::string spec = "0-" + std::to_string(k - 1);
  if (o.jobs_given && o.jobs < k) spec += "%" + std::to_string(o.jobs);
  return spec;
}

std::string Quote(const std::string& s) { return "'" + s + "'"; }  // CheckScriptPath allows no '

std::string JobScript(const Matrix& m, int k, int total, const fs::path& dir, const fs::path& exe,
                      const Options& o) {
  std::ostringstream s;
  s << "#!/bin/bash\n"
    << "# clothmpc sweep " << m.name << ": " << k << " of " << total
    << " runs as one Slurm job array, written by `clothmpc sweep --backend slurm`.\n"
    << "# Array task i runs the run folder on line i of tasks.txt exactly as the local pool runs one\n"
    << "# (clothmpc run, stderr.txt, failed.json when it fails, crashes or exceeds the time limit).\n"
    << "# Collect with `clothmpc sweep MATRIX --collect --out " << dir.string() << "`.\n"
    << "#SBATCH --job-name=clothmpc-sweep-" << m.name << "\n"
    << "#SBATCH --array=" << ArraySpec(k, o) << "\n"
    << "#SBATCH --ntasks=1\n"
    << "#SBATCH --cpus-per-task=1\n";
  if (o.time_limit_s > 0) {
    // The task kills its run at the limit itself (failed.json, as locally); Slurm's limit is
    // a backstop a minute later, in whole minutes as Slurm counts them.
    s << "#SBATCH --time=" << static_cast<long>(std::ceil(o.time_limit_s / 60.0)) + 1 << "\n";
  }
  s << "#SBATCH --output=" << (dir / "slurm" / "array").string() << "/%a/slurm.out\n"
    << "exec " << Quote(exe.string()) << " sweep --task " << Quote(dir.string()) << " \"$SLURM_ARRAY_TASK_ID\"";
  if (o.time_limit_s > 0) s << " --time-limit-s " << json(o.time_limit_s).dump();
  s << "\n";
  return s.str();
}

// DIR/slurm/array/<i> -> ../../runs/<hash>: Slurm's %a pattern then puts each task's
// output into its run folder.
void WriteArrayLinks(const fs::path& slurm_dir, const std::vector<const Run*>& todo) {
  std::error_code ec;
  fs::remove_all(slurm_dir / "array", ec);
  fs::create_directories(slurm_dir / "array", ec);
  if (ec) throw RuntimeError((slurm_dir / "array").string() + ": cannot create (" + ec.message() + ")");
  for (size_t i = 0; i < todo.size(); ++i) {
    const fs::path target = fs::path("..") / ".." / "runs" / todo[i]->hash;
    fs::create_directory_symlink(target, slurm_dir / "array" / std::to_string(i), ec);
    if (ec) throw RuntimeError((slurm_dir / "array").string() + ": cannot link task " + std::to_string(i) + " (" +
                               ec.message() + ")");
  }
}

void WaitForJob(const std::string& id, const Matrix& m, const std::vector<Run>& runs) {
  const auto t0 = Clock::now();
  std::string last;
  int failures = 0;
  for (;;) {
    bool ok = false;
    std::string error;
    const bool listed = JobListed(id, ok, error);
    if (ok && !listed) return;
    // A controller that is briefly unreachable is normal on a busy cluster; a minute of it is not.
    failures = ok ? 0 : failures + 1;
    if (failures >= 60) {
      throw RuntimeError("squeue --jobs=" + id + " failed 60 times in a row (" + error +
                         "); the job may still run: collect later with --collect");
    }
    const Counts c = CountRuns(runs);
    const double elapsed = std::chrono::duration<double>(Clock::now() - t0).count();
    char line[256];
    std::snprintf(line, sizeof line, "sweep %s: slurm job %s: %d/%d done, %d failed", m.name.c_str(), id.c_str(),
                  c.done, static_cast<int>(runs.size()), c.failed);
    if (line != last) {
      std::fprintf(stderr, "%s, %s elapsed\n", line, Duration(elapsed).c_str());
      last = line;
    }
    std::this_thread::sleep_for(std::chrono::seconds(1));
  }
}

}  // namespace

fs::path FindOnPath(const std::string& name) {
  const char* env = std::getenv("PATH");
  std::istringstream dirs(env ? env : "/bin:/usr/bin");  // execvp's default without PATH
  for (std::string d; std::getline(dirs, d, ':');) {
    const fs::path p = fs::path(d.empty() ? "." : d) / name;
    std::error_code ec;
    if (fs::is_regular_file(p, ec) && ::access(p.c_str(), X_OK) == 0) return p;
  }
  return {};
}

void CheckSlurmCommands(bool wait) {
  std::vector<std::string> needed = {"sbatch"};
  if (wait) needed.push_back("squeue");
  for (const std::string& name : needed) {
    if (!FindOnPath(name).empty()) continue;
    const char* path = std::getenv("PATH");
    throw InputError("clothmpc sweep --backend slurm: " + name + " is not on PATH (" +
                     (path ? path : "unset") +
                     "); install Slurm's client commands (Debian: slurm-client) or use --backend local");
  }
}

void CheckNoActiveJob(const fs::path& out) {
  const std::string id = ReadJobId(out);
  if (id.empty() || FindOnPath("squeue").empty()) return;
  bool ok = false;
  std::string error;
  if (JobListed(id, ok, error)) {
    throw InputError(out.string() + ": slurm job " + id +
                     " of this sweep is still queued or running (squeue --jobs=" + id +
                     "); wait for it (or scancel " + id + ") before running the sweep again");
  }
}

int SubmitSlurm(const Matrix& m, const std::vector<Run>& runs, const fs::path& out, const Options& o) {
  const fs::path dir = fs::absolute(out).lexically_normal();
  std::error_code ec;
  const fs::path exe = ThisExecutable();
  CheckScriptPath("--out", dir);
  CheckScriptPath("the clothmpc binary", exe);

  const int total = static_cast<int>(runs.size());
  WriteSweepFolder(out, m, runs);
  std::vector<const Run*> todo;
  for (const Run& r : runs) {
    if (!Finished(r)) todo.push_back(&r);
  }
  const int k = static_cast<int>(todo.size());
  WriteResults(out, m, runs);
  if (k == 0) {
    std::printf("sweep %s: all %d runs already finished in %s; nothing to submit\n  wrote %s/results.csv\n",
                m.name.c_str(), total, out.string().c_str(), out.string().c_str());
    return 0;
  }
  for (const Run* r : todo) PrepareRunFolder(*r);

  const fs::path slurm_dir = dir / "slurm";
  fs::create_directories(slurm_dir, ec);
  if (ec) throw RuntimeError(slurm_dir.string() + ": cannot create (" + ec.message() + ")");
  fs::remove(slurm_dir / "job_id", ec);  // names the job of this submission only
  std::string tasks;
  for (int i = 0; i < k; ++i) tasks += std::to_string(i) + " runs/" + todo[i]->hash + "\n";
  WriteFileAtomically(slurm_dir / "tasks.txt", tasks);
  WriteArrayLinks(slurm_dir, todo);
  WriteFileAtomically(slurm_dir / "job.sh", JobScript(m, k, total, dir, exe, o));

  std::vector<std::string> args = {"sbatch", "--parsable"};
  args.insert(args.end(), o.sbatch_args.begin(), o.sbatch_args.end());
  args.push_back((slurm_dir / "job.sh").string());
  const Output s = Capture(args);
  const std::string printed = Trimmed(s.out);
  const std::string id = printed.substr(0, printed.find(';'));  // "id" or "id;cluster"
  if (!Succeeded(s) || id.empty() || id.find_first_not_of("0123456789") != std::string::npos) {
    throw RuntimeError("sbatch " + (slurm_dir / "job.sh").string() + " failed (" + ExitText(s.status) +
                       "): " + Trimmed(s.err + " " + s.out) + "; fix it and run the same command again");
  }
  WriteFileAtomically(slurm_dir / "job_id", id + "\n");
  std::printf("sweep %s: submitted %d of %d runs as slurm job %s (array %s), %d already finished\n"
              "  wrote %s/{matrix.resolved.json, results.csv, runs/, slurm/job.sh, slurm/tasks.txt, slurm/job_id}\n"
              "  collect: clothmpc sweep %s --collect --out %s\n",
              m.name.c_str(), k, total, id.c_str(), ArraySpec(k, o).c_str(), total - k, out.string().c_str(),
              m.file.string().c_str(), out.string().c_str());
  std::fflush(stdout);
  if (!o.wait) return 0;
  WaitForJob(id, m, runs);
  return Collect(out, m, runs);
}

int RunSlurmTask(const fs::path& dir, int index, double time_limit_s) {
  const fs::path tasks_file = dir / "slurm" / "tasks.txt";
  std::istringstream lines(ReadText(tasks_file));
  std::string line;
  int n = 0;
  for (; n <= index && std::getline(lines, line); ++n) {
  }
  std::istringstream fields(line);
  int i = -1;
  std::string rel;
  if (n <= index || !(fields >> i >> rel) || i != index) {
    throw InputError(tasks_file.string() + ": no line for array index " + std::to_string(index) + " (" +
                     std::to_string(n) + " lines)");
  }
  PoolRun r;
  r.folder = dir / rel;
  json point;
  try {
    point = json::parse(ReadText(r.folder / "point.json"));
    r.index = point.at("index").get<int>();
    r.hash = point.at("hash").get<std::string>();
    r.point = point.at("axes");
    r.seed = point.at("seed").get<int64_t>();
  } catch (const json::exception& e) {
    throw InputError((r.folder / "point.json").string() + ": not a prepared run folder (" + e.what() + ")");
  }
  std::string name = "?";
  try {
    const json resolved = json::parse(ReadText(dir / "matrix.resolved.json"));
    name = resolved.at("matrix").value("name", fs::path(resolved.at("matrix_file").get<std::string>()).stem().string());
  } catch (const json::exception&) {
  }
  PoolOptions po{name, 1, time_limit_s, false, 1, 0};
  const PoolCounts c = RunPool({r}, po, [](const PoolRun&) {}, []() {});
  if (c.finished == 1) {
    std::fprintf(stderr, "sweep %s: run %d (%s) finished\n", name.c_str(), r.index + 1, r.hash.c_str());
  }
  return c.finished == 1 ? 0 : 1;
}

}  // namespace clothmpc::sweep
