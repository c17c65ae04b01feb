#include "commands.h"

#include <algorithm>
#include <sstream>

namespace clothmpc::app {

const std::vector<Command>& Commands() {
  static const std::vector<Command> commands = {
      {"run", &RunSpec, &RunCommand},
      {"validate", &ValidateSpec, &ValidateCommand},
      {"plugins", &PluginsSpec, &PluginsCommand},
      {"import", &ImportSpec, &ImportCommand},
      {"import --rosbag", &ImportRosbagSpec, &ImportRosbagCommand},
      {"replay", &ReplaySpec, &ReplayCommand},
      {"synth", &SynthSpec, &SynthCommand},
      {"diagnose", &DiagnoseSpec, &DiagnoseCommand},
      {"report", &ReportSpec, &ReportCommand},
      {"replay-closed-loop", &ReplayClosedLoopSpec, &ReplayClosedLoopCommand},
      {"sim-vs-real", &SimVsRealSpec, &SimVsRealCommand},
      {"camera-check", &CameraCheckSpec, &CameraCheckCommand},
      {"learn model", &LearnModelSpec, &LearnModelCommand},
      {"learn controller", &LearnControllerSpec, &LearnControllerCommand},
      {"sweep", &SweepSpec, &SweepCommand},
      {"plot", &PlotSpec, &PlotCommand},
      {"view", &ViewSpec, &ViewCommand},
      {"schema", &SchemaSpec, &SchemaCommand},
  };
  return commands;
}

std::string CommandKey(const std::vector<std::string>& words) {
  if (words.empty()) return "";
  const std::string& first = words[0];
  if (first == "learn") return words.size() > 1 ? "learn " + words[1] : "learn";
  if (first == "import") {
    // The bag import is its own command with its own flags; either of its sources selects it.
    for (const std::string& w : words) {
      if (w == "--rosbag" || w.rfind("--rosbag=", 0) == 0 || w == "--closed-loop" || w.rfind("--closed-loop=", 0) == 0) {
        return "import --rosbag";
      }
    }
  }
  return first;
}

std::string CommandList() {
  std::string list;
  std::vector<std::string> seen;
  for (const Command& c : Commands()) {
    const std::string word = c.key.substr(0, c.key.find(' '));
    if (std::find(seen.begin(), seen.end(), word) != seen.end()) continue;
    seen.push_back(word);
    list += (list.empty() ? "" : ", ") + word;
  }
  return "commands: " + list;
}

std::string TopUsage() {
  std::ostringstream out;
  out << "clothmpc: model predictive control of robotic cloth manipulation\n\nusage:\n";
  for (const Command& c : Commands()) {
    const CommandSpec& spec = c.spec();
    for (const UsageForm& form : spec.forms) {
      std::string line = "  clothmpc " + spec.name + (form.operands.empty() ? "" : " " + form.operands);
      if (form.only_listed ? !form.flags.empty() : !spec.flags.empty()) line += " [options]";
      if (&form == &spec.forms.front()) {
        // The summary beside the first form, or under it when the form is long.
        line += line.size() < 58 ? std::string(60 - line.size(), ' ') + spec.summary : "\n      " + spec.summary;
      }
      out << line << "\n";
    }
  }
  out << "  clothmpc --version\n"
      << "\n"
      << CommandList() << ".\n"
      << "Each command takes --help (a complete reference of it). Exit status: 0 ok, 1 runtime\n"
      << "failure, 2 bad input.\n"
      << "Plug-ins are searched in <binary>/../lib/clothmpc/plugins, then $CLOTHMPC_PLUGIN_PATH,\n"
      << "then the config's plugin_path. The authors' data pack is found at $CLOTHMPC_DATA, else\n"
      << "../shared/data next to the project.\n";
  return out.str();
}

}  // namespace clothmpc::app
