// A ROS 1 master of one test (shared/docs/infra-notes.md): `rosmaster --core -p PORT` on a free
// loopback port, ROS_MASTER_URI / ROS_HOSTNAME / ROS_IP = 127.0.0.1 and ROS_HOME in a fresh
// temporary folder exported to this process (and so to its children), stopped by its PID when
// the guard goes out of scope, also when an assertion fails (and by the kernel when the test
// process dies: PR_SET_PDEATHSIG). Missing ROS is a failure naming tools/setup, never a skip.
#ifndef CLOTHMPC_TESTS_ROS_SUPPORT_LOOPBACK_MASTER_H_
#define CLOTHMPC_TESTS_ROS_SUPPORT_LOOPBACK_MASTER_H_

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace clothmpc::testing {

/// The first executable `name` on PATH or in the Debian folders (a CI PATH may lack them).
inline std::string FindExecutable(const std::string& name) {
  const char* env = std::getenv("PATH");
  std::istringstream dirs(std::string(env ? env : "") + ":/usr/bin:/bin:/usr/sbin");
  for (std::string d; std::getline(dirs, d, ':');) {
    const std::filesystem::path p = std::filesystem::path(d) / name;
    if (!d.empty() && ::access(p.c_str(), X_OK) == 0) return p.string();
  }
  return "";
}

/// A free TCP port on 127.0.0.1 (0 when none).
inline int FreeLoopbackPort() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof a;
  int port = 0;
  if (fd >= 0 && ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0 &&
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) == 0) {
    port = ntohs(a.sin_port);
  }
  if (fd >= 0) ::close(fd);
  return port;
}

/// A child process with its output in a file, stopped by PID (SIGTERM, then SIGKILL after
/// 10 s) by Stop() or the destructor.
class ChildProcess {
 public:
  ChildProcess() = default;
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;
  ~ChildProcess() { Stop(); }

  void Start(const std::vector<std::string>& args, const std::filesystem::path& log) {
    std::vector<const char*> argv;
    for (const std::string& s : args) argv.push_back(s.c_str());
    argv.push_back(nullptr);
    const std::string log_s = log.string();
    log_ = log;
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
    exit_status_ = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    pid_ = -1;
    return false;
  }

  /// Waits for the child to exit by itself (true) or `timeout_s` to pass (false).
  bool Wait(double timeout_s) {
    const auto t0 = std::chrono::steady_clock::now();
    while (Running()) {
      if (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() > timeout_s) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return true;
  }

  void Stop() {
    if (!Running()) return;
    ::kill(pid_, SIGTERM);
    const auto t0 = std::chrono::steady_clock::now();
    int status = 0;
    while (::waitpid(pid_, &status, WNOHANG) == 0) {
      if (std::chrono::steady_clock::now() - t0 > std::chrono::seconds(10)) {
        ::kill(pid_, SIGKILL);
        ::waitpid(pid_, &status, 0);
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    pid_ = -1;
  }

  int exit_status() const { return exit_status_; }
  pid_t pid() const { return pid_; }
  std::string Log() const {
    std::ifstream in(log_);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }

 private:
  pid_t pid_ = -1;
  int exit_status_ = -1;
  std::filesystem::path log_;
};

/// The master. Start() returns "" or what went wrong.
class LoopbackMaster {
 public:
  explicit LoopbackMaster(const std::string& name)
      : dir_(std::filesystem::temp_directory_path() /
             ("clothmpc_ros_" + std::to_string(::getpid()) + "_" + name)) {}
  ~LoopbackMaster() {
    master_.Stop();
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }

  std::string Start() {
    const std::string rosmaster = FindExecutable("rosmaster");
    if (rosmaster.empty()) {
      return "rosmaster is not installed (Debian python3-rosmaster, ros-core-dev): run tools/setup";
    }
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
    std::filesystem::create_directories(dir_ / "ros_home");
    for (int attempt = 0; attempt < 3; ++attempt) {
      port_ = FreeLoopbackPort();
      if (port_ == 0) return "no free TCP port on 127.0.0.1";
      uri_ = "http://127.0.0.1:" + std::to_string(port_);
      ::setenv("ROS_MASTER_URI", uri_.c_str(), 1);
      ::setenv("ROS_HOSTNAME", "127.0.0.1", 1);
      ::setenv("ROS_IP", "127.0.0.1", 1);
      ::setenv("ROS_HOME", (dir_ / "ros_home").c_str(), 1);
      ::setenv("ROS_LOG_DIR", (dir_ / "ros_home" / "log").c_str(), 1);
      // The master's Python must be Debian's, with python3-rosmaster; pyenv shims on PATH are
      // not it.
      master_.Start({"/usr/bin/python3", rosmaster, "--core", "-p", std::to_string(port_), "-w", "2"},
                    dir_ / "rosmaster.log");
      if (WaitUntilUp(15.0)) return "";
      master_.Stop();
    }
    return "rosmaster did not come up on " + uri_ + ": " + master_.Log();
  }

  const std::string& uri() const { return uri_; }
  const std::filesystem::path& dir() const { return dir_; }
  /// The environment a child needs, as "K=V" words for `env`.
  std::string EnvWords() const {
    return "ROS_MASTER_URI=" + uri_ + " ROS_HOSTNAME=127.0.0.1 ROS_IP=127.0.0.1 ROS_HOME=" +
           (dir_ / "ros_home").string() + " ROS_LOG_DIR=" + (dir_ / "ros_home" / "log").string();
  }

 private:
  // The master answers XML-RPC on its port once it is up: a TCP connect is enough.
  bool WaitUntilUp(double timeout_s) {
    const auto t0 = std::chrono::steady_clock::now();
    while (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < timeout_s) {
      if (!master_.Running()) return false;
      const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
      sockaddr_in a{};
      a.sin_family = AF_INET;
      a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
      a.sin_port = htons(static_cast<uint16_t>(port_));
      const bool ok = ::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
      ::close(fd);
      if (ok) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return false;
  }

  std::filesystem::path dir_;
  int port_ = 0;
  std::string uri_;
  ChildProcess master_;
};

}  // namespace clothmpc::testing

#endif  // CLOTHMPC_TESTS_ROS_SUPPORT_LOOPBACK_MASTER_H_
