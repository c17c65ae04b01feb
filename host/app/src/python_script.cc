#include "python_script.h"

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>

extern char** environ;

namespace clothmpc::app {

namespace fs = std::filesystem;

std::string PlotPython() {
  if (const char* env = std::getenv("CLOTHMPC_PYTHON"); env != nullptr && *env != '\0') return env;
  if (::access("/usr/bin/python3", X_OK) == 0) return "/usr/bin/python3";
  return "python3";
}

ScriptRun RunPlotScript(const fs::path& script, const std::vector<std::string>& script_args) {
  ScriptRun run;
  run.python = PlotPython();
  std::error_code ec;
  if (!fs::is_regular_file(script, ec)) {
    run.outcome = ScriptRun::Outcome::kScriptMissing;
    return run;
  }
  std::vector<std::string> args = {run.python, script.string()};
  args.insert(args.end(), script_args.begin(), script_args.end());
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  std::cout.flush();
  std::fflush(stdout);
  pid_t pid = 0;
  const int rc = ::posix_spawnp(&pid, run.python.c_str(), nullptr, nullptr, argv.data(), environ);
  if (rc != 0) {
    run.outcome = ScriptRun::Outcome::kNoInterpreter;
    run.spawn_error = std::strerror(rc);
    return run;
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (WIFEXITED(status)) {
    run.status = WEXITSTATUS(status);
    run.outcome = run.status == 0     ? ScriptRun::Outcome::kOk
                  : run.status == 127 ? ScriptRun::Outcome::kNoInterpreter
                                      : ScriptRun::Outcome::kExited;
  } else {
    run.outcome = ScriptRun::Outcome::kSignalled;
    run.status = WIFSIGNALED(status) ? WTERMSIG(status) : 0;
  }
  return run;
}

std::string RunPythonScript(const fs::path& script, const std::vector<std::string>& args) {
  const ScriptRun r = RunPlotScript(script, args);
  switch (r.outcome) {
    case ScriptRun::Outcome::kOk:
      return "";
    case ScriptRun::Outcome::kScriptMissing:
      return script.string() + " not found (set CLOTHMPC_PROJECT_DIR to the project)";
    case ScriptRun::Outcome::kNoInterpreter:
      return "no Python interpreter " + r.python + (r.spawn_error.empty() ? "" : " (" + r.spawn_error + ")") +
             "; set $CLOTHMPC_PYTHON";
    case ScriptRun::Outcome::kExited:
      if (r.status == kScriptMissingModule) return r.python + " lacks numpy or matplotlib (install python3-matplotlib)";
      return r.python + " " + script.string() + " exited with status " + std::to_string(r.status);
    case ScriptRun::Outcome::kSignalled:
      break;
  }
  return r.python + " " + script.string() + " exited with status (signal)";
}

}  // namespace clothmpc::app
