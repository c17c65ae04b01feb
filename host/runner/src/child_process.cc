#include "clothmpc/runner/child_process.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

#include "clothmpc/common/error.h"

namespace clothmpc::runner {

pid_t SpawnSelf(const std::vector<std::string>& args, const std::filesystem::path& stderr_file) {
  // Everything the child needs is prepared before fork: after it, only async-signal-safe calls.
  std::vector<const char*> argv;
  for (const std::string& a : args) argv.push_back(a.c_str());
  argv.push_back(nullptr);
  const std::string err = stderr_file.string();
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0) throw RuntimeError(std::string("fork failed: ") + std::strerror(errno));
  if (pid == 0) {
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != parent) ::_exit(127);  // the parent died before prctl
    // A process group of its own: a terminal's Ctrl-C (SIGINT to the foreground group) reaches
    // only the parent, whose end kills the child (above). A run that saw the signal itself would
    // write an interrupted kpis.json into a folder that the resume must find unfinished.
    ::setpgid(0, 0);
    const int null_fd = ::open("/dev/null", O_RDWR);
    const int err_fd = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (null_fd >= 0) {
      ::dup2(null_fd, 0);
      ::dup2(null_fd, 1);
    }
    if (err_fd >= 0) ::dup2(err_fd, 2);
    ::execv("/proc/self/exe", const_cast<char* const*>(argv.data()));
    std::fprintf(stderr, "clothmpc: exec /proc/self/exe failed: %s\n", std::strerror(errno));
    ::_exit(127);
  }
  return pid;
}

}  // namespace clothmpc::runner
