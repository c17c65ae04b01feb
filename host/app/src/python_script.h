// The plotting scripts of tools/plot/ run under the plotting Python: one runner for every
// command that draws (report, plot, diagnose, sim-vs-real, learn).
#ifndef CLOTHMPC_HOST_APP_PYTHON_SCRIPT_H_
#define CLOTHMPC_HOST_APP_PYTHON_SCRIPT_H_

#include <filesystem>
#include <string>
#include <vector>

namespace clothmpc::app {

/// Exit status of the tools/plot scripts when numpy or matplotlib cannot be imported.
constexpr int kScriptMissingModule = 3;
/// Exit status of the tools/plot scripts for bad input (their one-line reason is on stderr).
constexpr int kScriptBadInput = 2;

/// How a script run ended.
struct ScriptRun {
  enum class Outcome {
    kOk,             ///< exit status 0
    kScriptMissing,  ///< the script file is not there (nothing was started)
    kNoInterpreter,  ///< the interpreter could not be started (spawn failed, or status 127)
    kExited,         ///< another exit status (`status`; kScriptMissingModule: numpy/matplotlib)
    kSignalled,      ///< killed by signal `status`
  };
  Outcome outcome = Outcome::kOk;
  int status = 0;
  std::string python;       ///< the interpreter used
  std::string spawn_error;  ///< strerror of a failed spawn ("" when the spawn succeeded)
};

/// The plotting Python: $CLOTHMPC_PYTHON, else /usr/bin/python3 (Debian's has
/// python3-matplotlib; a pyenv python3 first on PATH often not), else python3 on PATH.
std::string PlotPython();

/// Runs `script` with `args` under PlotPython() and waits; stdout is flushed first so that the
/// outputs keep their order.
ScriptRun RunPlotScript(const std::filesystem::path& script, const std::vector<std::string>& args);

/// RunPlotScript, then "" on success, else the one-line reason (no interpreter,
/// numpy/matplotlib missing, another status).
std::string RunPythonScript(const std::filesystem::path& script, const std::vector<std::string>& args);

}  // namespace clothmpc::app

#endif  // CLOTHMPC_HOST_APP_PYTHON_SCRIPT_H_
