// clothmpc sweep --backend slurm end to end, on a one-node Slurm cluster that each test starts
// in its own temporary folder from Debian's packages (its own munged, key and socket; its own
// slurm.conf with free ports, given to every command through SLURM_CONF; slurmctld -D and
// slurmd -D as children, stopped by PID whatever the test does). A small matrix through the job
// array gives the same files as the local backend (deterministic clock): results.csv, kpis.json
// and log.csv are byte-identical except for the measured wall-clock times (kpi2_s, kpi2_max_s,
// wall_time_s, real_time_factor; log.csv's compute_s). Failing and timed-out runs get the local
// pool's failed.json; resume and --collect; no sbatch on PATH is exit 2 with nothing written.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <set>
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
using ::testing::StartsWith;
using Clock = std::chrono::steady_clock;

const std::string kSource = CLOTHMPC_SOURCE_DIR;
const std::string kBase = kSource + "/configs/sim_lin.json";
const std::string kShort = kSource + "/configs/sweeps/short_traj.json";

// A scheduler that hangs fails the test after 5 minutes instead of holding up ctest.
const std::string kBounded = "timeout -k 10 300";

// Measured wall-clock times: the only values that differ between two runs of one config.
const std::set<std::string> kTimed = {"kpi2_s", "kpi2_max_s", "wall_time_s", "real_time_factor"};

// ---------------------------------------------------------------------------------------
// Processes.

// The daemons live in /usr/sbin, which a CI user's PATH may lack.
std::string Which(const std::string& name) {
  const char* env = std::getenv("PATH");
  std::istringstream dirs(std::string(env ? env : "") + ":/usr/sbin:/sbin:/usr/bin:/bin");
  for (std::string d; std::getline(dirs, d, ':');) {
    const fs::path p = fs::path(d) / name;
    if (!d.empty() && ::access(p.c_str(), X_OK) == 0) return p.string();
  }
  return "";
}

struct Shell {
  int status = -1;
  std::string out;  // stdout and stderr
};

Shell Sh(const std::string& command) {
  Shell r;
  FILE* p = ::popen((command + " 2>&1").c_str(), "r");
  if (p == nullptr) return r;
  char buf[4096];
  for (size_t n; (n = std::fread(buf, 1, sizeof buf, p)) > 0;) r.out.append(buf, n);
  const int status = ::pclose(p);
  r.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

std::string TailOf(const fs::path& file, size_t bytes = 1500) {
  const std::string s = ReadFile(file);
  return s.size() > bytes ? "..." + s.substr(s.size() - bytes) : s;
}

// A daemon run in the foreground as a child of the test, its stdout and stderr in `log`. The
// guard stops it by its PID (SIGTERM, SIGKILL after 10 s) when it goes out of scope, so a
// failed assertion never leaves it behind; a test killed from outside takes it along
// (PR_SET_PDEATHSIG).
class Daemon {
 public:
  Daemon() = default;
  Daemon(const Daemon&) = delete;
  Daemon& operator=(const Daemon&) = delete;
  ~Daemon() { Stop(); }

  void Start(const std::vector<std::string>& args, const fs::path& log) {
    std::vector<const char*> argv;
    for (const std::string& a : args) argv.push_back(a.c_str());
    argv.push_back(nullptr);
    const std::string log_s = log.string();
    const pid_t parent = ::getpid();
    pid_ = ::fork();
    if (pid_ == 0) {
      ::prctl(PR_SET_PDEATHSIG, SIGTERM);
      if (::getppid() != parent) ::_exit(127);
      const int null_fd = ::open("/dev/null", O_RDONLY);
      const int log_fd = ::open(log_s.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      ::dup2(null_fd, 0);
      ::dup2(log_fd, 1);
      ::dup2(log_fd, 2);
      ::execv(argv[0], const_cast<char* const*>(argv.data()));
      ::_exit(127);
    }
  }

  bool Running() {
    if (pid_ <= 0) return false;
    int status = 0;
    if (::waitpid(pid_, &status, WNOHANG) == 0) return true;
    pid_ = -1;
    return false;
  }

  void Stop() {
    if (!Running()) return;
    ::kill(pid_, SIGTERM);
    const auto t0 = Clock::now();
    int status = 0;
    while (::waitpid(pid_, &status, WNOHANG) == 0) {
      if (Clock::now() - t0 > std::chrono::seconds(10)) {
        ::kill(pid_, SIGKILL);
        ::waitpid(pid_, &status, 0);
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    pid_ = -1;
  }

 private:
  pid_t pid_ = -1;
};

// Two distinct free TCP ports on loopback (held open together so that they differ), so that
// clusters of tests running in parallel do not meet.
std::vector<int> FreePorts(int n) {
  std::vector<int> fds, ports;
  for (int i = 0; i < n; ++i) {
    const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    a.sin_port = 0;
    socklen_t len = sizeof a;
    if (fd < 0 || ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 ||
        ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) != 0) {
      ports.push_back(0);
    } else {
      ports.push_back(ntohs(a.sin_port));
    }
    fds.push_back(fd);
  }
  for (int fd : fds) ::close(fd);
  return ports;
}

std::string ShortHostname() {
  char buf[256] = {};
  ::gethostname(buf, sizeof buf - 1);
  std::string h = buf;
  return h.substr(0, h.find('.'));
}

// ---------------------------------------------------------------------------------------
// The cluster.

// A one-node Slurm cluster in `dir`. Start() returns "" or what went wrong; the destructor
// cancels every job of the cluster, then stops slurmd, slurmctld and munged by PID.
class SlurmCluster {
 public:
  explicit SlurmCluster(fs::path dir) : dir_(std::move(dir)) {}
  SlurmCluster(const SlurmCluster&) = delete;
  SlurmCluster& operator=(const SlurmCluster&) = delete;

  ~SlurmCluster() {
    if (slurmctld_.Running()) {
      // Steps still running (a test that failed mid-way) would outlive slurmd.
      Sh("scancel --user=" + std::to_string(::getuid()));
      const auto t0 = Clock::now();
      while (Clock::now() - t0 < std::chrono::seconds(15)) {
        const Shell q = Sh("squeue --noheader --format=%i");
        if (q.status != 0 || q.out.empty()) break;
        std::this_thread::sleep_for(std::chrono::milliseconds(200));
      }
    }
    slurmd_.Stop();
    slurmctld_.Stop();
    munged_.Stop();
    std::error_code ec;
    fs::remove(dir_ / "munge" / "munge.key", ec);
    ::unsetenv("SLURM_CONF");
  }

  std::string Start() {
    if (::geteuid() != 0) return "the Slurm test starts slurmd, which needs root; run it as root (CI does)";
    std::map<std::string, std::string> bin;
    for (const char* name : {"munged", "slurmctld", "slurmd", "sinfo", "sbatch", "squeue", "scancel"}) {
      bin[name] = Which(name);
      if (bin[name].empty()) {
        return std::string(name) + " not found (PATH, /usr/sbin): Slurm or munge is not installed; "
               "run tools/setup (it installs slurm-wlm and munge)";
      }
    }
    if (std::string e = StartMunge(bin["munged"]); !e.empty()) return e;
    const std::vector<int> ports = FreePorts(2);
    if (ports[0] == 0 || ports[1] == 0) return "no free TCP port on 127.0.0.1 for slurmctld and slurmd";
    WriteConf(ports[0], ports[1]);
    ::setenv("SLURM_CONF", (dir_ / "slurm.conf").c_str(), 1);
    slurmctld_.Start({bin["slurmctld"], "-D", "-f", (dir_ / "slurm.conf").string()}, dir_ / "slurmctld.out");
    slurmd_.Start({bin["slurmd"], "-D", "-f", (dir_ / "slurm.conf").string()}, dir_ / "slurmd.out");
    // The node registers within seconds; a minute means something is wrong (the logs say what).
    const auto t0 = Clock::now();
    Shell s;
    while (Clock::now() - t0 < std::chrono::seconds(60)) {
      if (!slurmctld_.Running() || !slurmd_.Running()) break;
      s = Sh("sinfo --noheader --nodes=" + host_ + " --format=%t");
      if (s.status == 0 && s.out == "idle\n") return "";
      std::this_thread::sleep_for(std::chrono::milliseconds(250));
    }
    return "the Slurm node " + host_ + " did not become idle within 60 s (slurmctld " +
           (slurmctld_.Running() ? "running" : "exited") + ", slurmd " + (slurmd_.Running() ? "running" : "exited") +
           "); last sinfo: " + s.out + "\nslurmctld log:\n" + TailOf(dir_ / "slurmctld.log") +
           TailOf(dir_ / "slurmctld.out") + "\nslurmd log:\n" + TailOf(dir_ / "slurmd.log") +
           TailOf(dir_ / "slurmd.out");
  }

 private:
  // A private munged (key, socket, seed, log in dir/munge): no state shared with the machine's
  // munge or with clusters of tests running in parallel, and nothing written to /etc or /run.
  std::string StartMunge(const std::string& munged) {
    const fs::path m = dir_ / "munge";
    fs::create_directories(m);
    // munged checks: the socket folder searchable by all, nothing writable by others, the key
    // readable by its owner only.
    fs::permissions(dir_, fs::perms(0755));
    fs::permissions(m, fs::perms(0755));
    std::random_device rd;
    std::string key(1024, '\0');
    for (char& c : key) c = static_cast<char>(rd() & 0xff);
    {
      std::ofstream k(m / "munge.key", std::ios::binary);
      k << key;
    }
    fs::permissions(m / "munge.key", fs::perms(0400));
    socket_ = m / "munge.socket";
    munged_.Start({munged, "--foreground", "--socket=" + socket_.string(), "--key-file=" + (m / "munge.key").string(),
                   "--pid-file=" + (m / "munged.pid").string(), "--log-file=" + (m / "munged.log").string(),
                   "--seed-file=" + (m / "munged.seed").string()},
                  m / "munged.out");
    const auto t0 = Clock::now();
    while (Clock::now() - t0 < std::chrono::seconds(20)) {
      if (!munged_.Running()) break;
      if (fs::exists(socket_)) return "";
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return "munged did not start (socket " + socket_.string() + "):\n" + TailOf(m / "munged.log") +
           TailOf(m / "munged.out");
  }

  void WriteConf(int ctld_port, int slurmd_port) {
    host_ = ShortHostname();
    const long cpus = ::sysconf(_SC_NPROCESSORS_ONLN);
    // RealMemory may not exceed the node's, or slurmd's node is drained.
    const long mb = std::max(100L, ::sysconf(_SC_PHYS_PAGES) / 1024 * ::sysconf(_SC_PAGE_SIZE) / 1024 / 2);
    const std::string d = dir_.string();
    fs::create_directories(dir_ / "state");
    fs::create_directories(dir_ / "spool");
    std::ostringstream c;
    c << "ClusterName=clothmpctest\n"
      << "SlurmctldHost=" << host_ << "(127.0.0.1)\n"
      << "SlurmctldPort=" << ctld_port << "\nSlurmdPort=" << slurmd_port << "\n"
      << "SlurmUser=root\nAuthType=auth/munge\nCredType=cred/munge\n"
      << "AuthInfo=socket=" << socket_.string() << "\n"
      << "ProctrackType=proctrack/linuxproc\nTaskPlugin=task/none\nMpiDefault=none\n"
      << "SelectType=select/cons_tres\nSelectTypeParameters=CR_Core\n"
      << "AccountingStorageType=accounting_storage/none\nJobAcctGatherType=jobacct_gather/none\n"
      << "ReturnToService=2\n"
      << "StateSaveLocation=" << d << "/state\nSlurmdSpoolDir=" << d << "/spool\n"
      << "SlurmctldPidFile=" << d << "/slurmctld.pid\nSlurmdPidFile=" << d << "/slurmd.pid\n"
      << "SlurmctldLogFile=" << d << "/slurmctld.log\nSlurmdLogFile=" << d << "/slurmd.log\n"
      << "NodeName=" << host_ << " NodeAddr=127.0.0.1 CPUs=" << cpus << " RealMemory=" << mb << " State=UNKNOWN\n"
      << "PartitionName=test Nodes=" << host_ << " Default=YES MaxTime=INFINITE State=UP\n";
    WriteFile(dir_ / "slurm.conf", c.str());
  }

  fs::path dir_;
  fs::path socket_;
  std::string host_;
  // Declared in start order: stopped in reverse by the destructor's explicit calls.
  Daemon munged_;
  Daemon slurmctld_;
  Daemon slurmd_;
};

// ---------------------------------------------------------------------------------------
// Matrices and comparisons.

json Matrix(const json& axes, const json& extra = json::object()) {
  json m = {{"format", "clothmpc-sweep/1"},
            {"base", kBase},
            {"set", {{"/reference/trajectory", kShort}, {"/solver", {{"plugin", "solver/sqp"}}}}},
            {"axes", axes}};
  for (auto it = extra.begin(); it != extra.end(); ++it) m[it.key()] = it.value();
  return m;
}

fs::path WriteMatrix(const fs::path& dir, const json& m, const std::string& name = "m.json") {
  const fs::path p = dir / name;
  WriteFile(p, m.dump(2));
  return p;
}

std::string Sweep(const fs::path& matrix, const fs::path& out, const std::string& options) {
  return "sweep '" + matrix.string() + "' --out '" + out.string() + "' " + options;
}

std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> cells(1);
  for (char c : line) {
    if (c == ',') {
      cells.emplace_back();
    } else {
      cells.back() += c;
    }
  }
  return cells;
}

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  return lines;
}

// Compares two CSV files (no quoted fields here) cell by cell, byte for byte, except the
// columns named in `timed`, which must merely be present.
void ExpectSameCsv(const fs::path& a, const fs::path& b, const std::set<std::string>& timed) {
  const auto la = Lines(ReadFile(a)), lb = Lines(ReadFile(b));
  ASSERT_EQ(la.size(), lb.size()) << a << " vs " << b;
  ASSERT_FALSE(la.empty()) << a;
  ASSERT_EQ(la[0], lb[0]) << "headers of " << a << " and " << b;
  const auto header = Split(la[0]);
  std::set<size_t> skip;
  for (size_t i = 0; i < header.size(); ++i) {
    if (timed.count(header[i])) skip.insert(i);
  }
  EXPECT_EQ(skip.size(), timed.size()) << "not every timed column is in " << a;
  for (size_t r = 1; r < la.size(); ++r) {
    const auto ca = Split(la[r]), cb = Split(lb[r]);
    ASSERT_EQ(ca.size(), cb.size()) << a << " row " << r;
    for (size_t i = 0; i < ca.size(); ++i) {
      if (skip.count(i)) continue;
      EXPECT_EQ(ca[i], cb[i]) << a << " row " << r << " column " << header[i];
    }
  }
}

// The run folders of both sweeps hold the same files (kpis.json: every value but the timed
// ones, compared exactly; log.csv: every column but compute_s).
void ExpectSameRunFolders(const fs::path& slurm, const fs::path& local) {
  const json plan = ReadJson(local / "matrix.resolved.json");
  EXPECT_EQ(ReadJson(slurm / "matrix.resolved.json")["runs"], plan["runs"]);
  for (const json& run : plan["runs"]) {
    const std::string h = run["hash"];
    const fs::path s = slurm / "runs" / h, l = local / "runs" / h;
    for (const char* f : {"point.json", "run.config.json", "config.resolved.json"}) {
      EXPECT_EQ(ReadFile(s / f), ReadFile(l / f)) << h << "/" << f;
    }
    json ks = ReadJson(s / "kpis.json"), kl = ReadJson(l / "kpis.json");
    for (const std::string& k : kTimed) {
      EXPECT_TRUE(ks.contains(k) && kl.contains(k)) << h << " " << k;
      ks.erase(k);
      kl.erase(k);
    }
    EXPECT_EQ(ks.dump(), kl.dump()) << h << "/kpis.json";
    ExpectSameCsv(s / "log.csv", l / "log.csv", {"compute_s"});
    EXPECT_TRUE(fs::exists(s / "slurm.out")) << h << ": Slurm's output is not in the run folder";
  }
}

std::map<std::string, fs::file_time_type> KpiTimes(const fs::path& out) {
  std::map<std::string, fs::file_time_type> t;
  for (const auto& e : fs::directory_iterator(out / "runs")) {
    const fs::path k = e.path() / "kpis.json";
    if (fs::exists(k)) t[e.path().filename().string()] = fs::last_write_time(k);
  }
  return t;
}

// ---------------------------------------------------------------------------------------
// Tests.

TEST(SweepSlurm, JobArrayGivesTheLocalBackendsFilesAndResumes) {
  const fs::path dir = FreshDir("sweep_slurm_same");
  SlurmCluster cluster(dir / "cluster");
  const std::string started = cluster.Start();
  ASSERT_EQ(started, "");
  // 2 x 2 runs of ~0.5 s each (60 steps, SQP), at most 2 at once.
  const json axes = {{{"pointer", "/controller/horizon_steps"}, {"values", {5, 10}}},
                     {{"pointer", "/controller/q"}, {"values", {1.0, 2.0}}}};
  const fs::path file = WriteMatrix(dir, Matrix(axes));
  const fs::path s = dir / "slurm", l = dir / "local";

  const CliResult r = RunCli(Sweep(file, s, "--backend slurm -j 2 --time-limit-s 60 --wait"), kBounded);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_THAT(r.out, HasSubstr("submitted 4 of 4 runs as slurm job "));
  EXPECT_THAT(r.out, HasSubstr("(array 0-3%2)"));
  EXPECT_THAT(r.out, HasSubstr("4 runs: 4 done, 0 failed, 0 unfinished"));
  const std::string job = ReadFile(s / "slurm" / "job.sh");
  EXPECT_THAT(job, StartsWith("#!/bin/bash\n"));
  EXPECT_THAT(job, HasSubstr("\n#SBATCH --array=0-3%2\n"));
  EXPECT_THAT(job, HasSubstr("\n#SBATCH --time=2\n"));  // 60 s + a minute's backstop
  EXPECT_THAT(job, HasSubstr("\n#SBATCH --output=" + s.string() + "/slurm/array/%a/slurm.out\n"));
  EXPECT_THAT(job, HasSubstr(" sweep --task '" + s.string() + "' \"$SLURM_ARRAY_TASK_ID\" --time-limit-s 60"));
  const std::string id = ReadFile(s / "slurm" / "job_id");
  ASSERT_FALSE(id.empty());
  EXPECT_EQ(id.find_first_not_of("0123456789\n"), std::string::npos) << id;
  EXPECT_THAT(r.out, HasSubstr("slurm job " + id.substr(0, id.size() - 1) + " "));
  const json plan = ReadJson(s / "matrix.resolved.json");
  const auto tasks = Lines(ReadFile(s / "slurm" / "tasks.txt"));
  ASSERT_EQ(tasks.size(), 4u);
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(tasks[i], std::to_string(i) + " runs/" + plan["runs"][i]["hash"].get<std::string>());
  }

  const CliResult c = RunCli(Sweep(file, s, "--collect"));
  EXPECT_EQ(c.exit_code, 0) << c.err;
  EXPECT_THAT(c.out, HasSubstr("4 runs: 4 done, 0 failed, 0 unfinished"));

  const CliResult local = RunCli(Sweep(file, l, "-j 2 --time-limit-s 60"));
  ASSERT_EQ(local.exit_code, 0) << local.err;
  ExpectSameCsv(s / "results.csv", l / "results.csv", kTimed);
  ExpectSameRunFolders(s, l);

  // A run lost (as if its task had been killed): --collect counts it unfinished, and the same
  // command resubmits only that run, leaving the finished ones untouched.
  const std::string lost = plan["runs"][1]["hash"];
  fs::remove(s / "runs" / lost / "kpis.json");
  const CliResult partial = RunCli(Sweep(file, s, "--collect"));
  EXPECT_EQ(partial.exit_code, 1) << partial.err;
  EXPECT_THAT(partial.out, HasSubstr("4 runs: 3 done, 0 failed, 1 unfinished"));
  EXPECT_THAT(partial.err, HasSubstr("1 of 4 runs unfinished (slurm job "));
  EXPECT_THAT(Lines(ReadFile(s / "results.csv"))[2], HasSubstr(",pending"));
  const auto before = KpiTimes(s);
  const CliResult again = RunCli(Sweep(file, s, "--backend slurm -j 2 --time-limit-s 60 --wait"), kBounded);
  ASSERT_EQ(again.exit_code, 0) << again.out << again.err;
  EXPECT_THAT(again.out, HasSubstr("submitted 1 of 4 runs as slurm job "));
  EXPECT_THAT(again.out, HasSubstr("(array 0-0), 3 already finished"));
  EXPECT_EQ(Lines(ReadFile(s / "slurm" / "tasks.txt")), std::vector<std::string>{"0 runs/" + lost});
  const auto after = KpiTimes(s);
  ASSERT_EQ(after.size(), 4u);
  for (const auto& [hash, mtime] : before) EXPECT_EQ(after.at(hash), mtime) << hash << " was rerun";
  ExpectSameCsv(s / "results.csv", l / "results.csv", kTimed);
  ExpectSameRunFolders(s, l);

  // Nothing left to do: nothing submitted.
  const CliResult done = RunCli(Sweep(file, s, "--backend slurm"), kBounded);
  EXPECT_EQ(done.exit_code, 0) << done.err;
  EXPECT_THAT(done.out, HasSubstr("all 4 runs already finished"));
  EXPECT_EQ(KpiTimes(s), after);
}

TEST(SweepSlurm, FailingAndTimedOutRunsGetTheLocalFailureRecords) {
  const fs::path dir = FreshDir("sweep_slurm_fail");
  SlurmCluster cluster(dir / "cluster");
  const std::string started = cluster.Start();
  ASSERT_EQ(started, "");
  // One run that finishes, one whose solver fails at creation (exit 2, after validation), one
  // that sleeps 0.5 s per solve and is killed at the 3 s limit.
  json m = Matrix({{{"pointer", "/solver"},
                    {"values", {{{"plugin", "solver/sqp"}},
                                {{"plugin", "solver/throws_on_create"}},
                                {{"plugin", "solver/sleepy"}, {"sleep_s", 0.5}}}}}});
  m["set"]["/plugin_path"] = {CLOTHMPC_BAD_PLUGIN_DIR, CLOTHMPC_TEST_PLUGIN_DIR};
  m["set"].erase("/solver");
  const fs::path file = WriteMatrix(dir, m);
  const fs::path s = dir / "slurm", l = dir / "local";

  const CliResult r = RunCli(Sweep(file, s, "--backend slurm -j 2 --time-limit-s 3 --wait"), kBounded);
  EXPECT_EQ(r.exit_code, 1) << r.out << r.err;
  EXPECT_THAT(r.out, HasSubstr("3 runs: 1 done, 2 failed, 0 unfinished"));
  EXPECT_THAT(r.err, HasSubstr("2 of 3 runs failed"));
  const json plan = ReadJson(s / "matrix.resolved.json");
  ASSERT_EQ(plan["runs"].size(), 3u);
  auto folder = [&](const fs::path& out, int i) { return out / "runs" / plan["runs"][i]["hash"].get<std::string>(); };
  EXPECT_TRUE(fs::exists(folder(s, 0) / "kpis.json"));
  EXPECT_FALSE(fs::exists(folder(s, 0) / "failed.json"));
  const json f1 = ReadJson(folder(s, 1) / "failed.json");
  EXPECT_EQ(f1["exit_status"], 2);
  EXPECT_EQ(f1["timed_out"], false);
  EXPECT_THAT(f1["stderr_tail"].get<std::string>(), HasSubstr("licence server unreachable"));
  const json f2 = ReadJson(folder(s, 2) / "failed.json");
  EXPECT_EQ(f2["timed_out"], true);
  EXPECT_EQ(f2["signal"], SIGKILL);
  EXPECT_TRUE(f2["exit_status"].is_null());
  EXPECT_EQ(f2["time_limit_s"], 3);
  const auto rows = Lines(ReadFile(s / "results.csv"));
  ASSERT_EQ(rows.size(), 4u);
  EXPECT_THAT(rows[1], HasSubstr(",ok,"));
  EXPECT_THAT(rows[2], HasSubstr(",failed"));
  EXPECT_THAT(rows[3], HasSubstr(",failed"));

  const CliResult c = RunCli(Sweep(file, s, "--collect"));
  EXPECT_EQ(c.exit_code, 1) << c.err;
  EXPECT_THAT(c.out, HasSubstr("3 runs: 1 done, 2 failed, 0 unfinished"));

  // The local pool writes the same records, but for the measured wall time, the sweep folder
  // in paths and, for the run killed mid-way, whatever its stderr held at that moment.
  const CliResult local = RunCli(Sweep(file, l, "-j 2 --time-limit-s 3"));
  EXPECT_EQ(local.exit_code, 1) << local.err;
  ExpectSameCsv(s / "results.csv", l / "results.csv", kTimed);
  auto record = [&](const fs::path& out, int i) {
    json f = ReadJson(folder(out, i) / "failed.json");
    f.erase("wall_time_s");
    if (i == 2) f.erase("stderr_tail");
    std::string text = f.dump(2);
    for (size_t at; (at = text.find(out.string())) != std::string::npos;) text.replace(at, out.string().size(), "DIR");
    return text;
  };
  for (int i = 1; i < 3; ++i) EXPECT_EQ(record(s, i), record(l, i)) << i;
}

TEST(SweepSlurm, WithoutSbatchOnPathExits2AndWritesNothing) {
  const fs::path dir = FreshDir("sweep_slurm_nosbatch");
  const fs::path file = WriteMatrix(dir, Matrix({{{"pointer", "/controller/horizon_steps"}, {"values", {5, 10}}}}));
  const fs::path out = dir / "out";
  const CliResult r = RunCli(Sweep(file, out, "--backend slurm --wait"), "PATH=" + (dir / "empty").string());
  EXPECT_EQ(r.exit_code, 2) << r.out << r.err;
  EXPECT_EQ(r.err, "clothmpc sweep --backend slurm: sbatch is not on PATH (" + (dir / "empty").string() +
                       "); install Slurm's client commands (Debian: slurm-client) or use --backend local\n");
  EXPECT_EQ(r.out, "");
  EXPECT_FALSE(fs::exists(out));
}

TEST(SweepSlurm, BackendOptionsAreCheckedBeforeAnythingIsWritten) {
  const fs::path dir = FreshDir("sweep_slurm_options");
  const fs::path file = WriteMatrix(dir, Matrix({{{"pointer", "/controller/horizon_steps"}, {"values", {5, 10}}}}));
  const fs::path out = dir / "out";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"--backend pbs", "--backend pbs: expected local or slurm"},
      {"--wait", "--wait needs --backend slurm; see --help"},
      {"--sbatch-arg=--partition=x", "--sbatch-arg needs --backend slurm; see --help"},
      {"--collect -j 2", "clothmpc sweep MATRIX --collect takes only --out DIR; see --help"},
      {"--collect", out.string() + ": no sweep to collect (no matrix.resolved.json); give the --out of the sweep"},
  };
  for (const auto& [options, error] : cases) {
    const CliResult r = RunCli(Sweep(file, out, options));
    EXPECT_EQ(r.exit_code, 2) << options << "\n" << r.err;
    EXPECT_EQ(r.err, error + "\n") << options;
    EXPECT_FALSE(fs::exists(out)) << options;
  }
}

}  // namespace
}  // namespace clothmpc::testing
