// Every `clothmpc` command: its declaration (flags, usage, --help) and its body. The registry
// (Commands()) is what main dispatches on and what the usage text and the tests list.
#ifndef CLOTHMPC_HOST_APP_COMMANDS_H_
#define CLOTHMPC_HOST_APP_COMMANDS_H_

#include <string>
#include <vector>

#include "command_line.h"

namespace clothmpc::app {

/// One command of the registry.
struct Command {
  std::string key;  ///< how main selects it: "run", "learn model", "import --rosbag"
  const CommandSpec& (*spec)();
  /// Runs the command on its parsed arguments; returns the exit status.
  /// @throws InputError (exit 2, nothing written) for bad input; RuntimeError (exit 1).
  int (*run)(const ParsedArgs&);
};

/// Every command in the order of the usage text.
const std::vector<Command>& Commands();

/// The command's key for argv (from `first`: the words after `clothmpc`), or "" for an unknown
/// command. `learn` takes its subcommand from the next word; `import` with --rosbag or
/// --closed-loop is the bag import.
std::string CommandKey(const std::vector<std::string>& words);

/// The top-level usage: every command's forms, the "commands: ..." list, the search paths.
std::string TopUsage();

/// "commands: run, validate, ..." (every first word of the registry, once).
std::string CommandList();

/// `--set /json/pointer=value`, as every command that reads a config takes it.
inline const Flag kSetFlag = {"--set", "/json/pointer=value", "overrides one config value (JSON, or a bare string)", true};

const CommandSpec& RunSpec();
int RunCommand(const ParsedArgs& args);
const CommandSpec& ValidateSpec();
int ValidateCommand(const ParsedArgs& args);
const CommandSpec& PluginsSpec();
int PluginsCommand(const ParsedArgs& args);
const CommandSpec& SchemaSpec();
int SchemaCommand(const ParsedArgs& args);
const CommandSpec& ImportSpec();
int ImportCommand(const ParsedArgs& args);
const CommandSpec& ImportRosbagSpec();
int ImportRosbagCommand(const ParsedArgs& args);
const CommandSpec& ReplaySpec();
int ReplayCommand(const ParsedArgs& args);
const CommandSpec& SynthSpec();
int SynthCommand(const ParsedArgs& args);
const CommandSpec& DiagnoseSpec();
int DiagnoseCommand(const ParsedArgs& args);
const CommandSpec& ReportSpec();
int ReportCommand(const ParsedArgs& args);
const CommandSpec& ReplayClosedLoopSpec();
int ReplayClosedLoopCommand(const ParsedArgs& args);
const CommandSpec& CameraCheckSpec();
int CameraCheckCommand(const ParsedArgs& args);
const CommandSpec& SimVsRealSpec();
int SimVsRealCommand(const ParsedArgs& args);
const CommandSpec& LearnModelSpec();
int LearnModelCommand(const ParsedArgs& args);
const CommandSpec& LearnControllerSpec();
int LearnControllerCommand(const ParsedArgs& args);
const CommandSpec& SweepSpec();
int SweepCommand(const ParsedArgs& args);
const CommandSpec& PlotSpec();
int PlotCommand(const ParsedArgs& args);
const CommandSpec& ViewSpec();
int ViewCommand(const ParsedArgs& args);

}  // namespace clothmpc::app

#endif  // CLOTHMPC_HOST_APP_COMMANDS_H_
