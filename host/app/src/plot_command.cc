// `clothmpc plot SWEEP_DIR`: the figure of a sweep's matrix (the paper's ablation figures,
// Sec. IV-B and V), drawn by tools/plot/sweep_plot.py from SWEEP_DIR/matrix.resolved.json and
// SWEEP_DIR/results.csv.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "clothmpc/common/error.h"
#include "clothmpc/common/paths.h"
#include "commands.h"
#include "python_script.h"

namespace clothmpc::app {
namespace {

namespace fs = std::filesystem;

struct Options {
  std::string sweep_dir;
  std::string out;
  std::string figure;
  bool list = false;
};

Options ReadOptions(const ParsedArgs& p) {
  Options o;
  o.out = p.Get("--out");
  o.figure = p.Get("--figure");
  o.list = p.Has("--list");
  if (o.list) return o;
  if (p.positional().size() != 1) throw InputError("clothmpc plot takes exactly one SWEEP_DIR; see --help");
  o.sweep_dir = p.positional()[0];
  return o;
}

}  // namespace

const CommandSpec& PlotSpec() {
  static const CommandSpec spec = {
      "plot",
      "the figure of a sweep (the paper's ablations)",
      {{"SWEEP_DIR", {"--out", "--figure"}, true}, {"--list", {}, true}},
      "Draws the figure of a sweep (the paper's ablations: configs/paper/*_matrix.json) from\n"
      "SWEEP_DIR/matrix.resolved.json and SWEEP_DIR/results.csv, as written by clothmpc sweep.\n"
      "The figure is the matrix's /plot/figure (its other /plot keys are the figure's options),\n"
      "or --figure NAME; --list prints the known figures. Writes <figure>.png, <figure>.pdf and\n"
      "<figure>.json (the numbers the figure shows) into SWEEP_DIR or --out DIR, each atomically.\n"
      "Runs that failed or have not run yet are drawn as gaps and counted in the title.\n"
      "A folder of clothmpc learn controller --all (report.csv, no matrix.resolved.json) gives the\n"
      "24 learned controllers beside the authors' (Fig. 3_qaDu_RMSE): controller_structures.*,\n"
      "drawn by tools/plot/controller_structures_plot.py.\n"
      "Python: $CLOTHMPC_PYTHON, else /usr/bin/python3, else python3 on PATH, with numpy and\n"
      "matplotlib; the script is tools/plot/sweep_plot.py of the project.\n"
      "Exit status: 0 ok, 1 Python or matplotlib missing, 2 bad input (nothing written):\n"
      "not a sweep folder, an unknown figure or option, results.csv without the columns the\n"
      "figure needs, no finished run.\n",
      {{"--out", "DIR", "the figure's folder (default SWEEP_DIR)"},
       {"--figure", "NAME", "the figure (default: the matrix's /plot/figure)"},
       {"--list", "", "print the known figures"}},
      ""};
  return spec;
}

int PlotCommand(const ParsedArgs& parsed) {
  const Options o = ReadOptions(parsed);
  std::error_code ec;
  // A learn-controller report folder has its own figure and script.
  const bool controllers = !o.list && fs::is_regular_file(fs::path(o.sweep_dir) / "report.csv", ec) &&
                           !fs::exists(fs::path(o.sweep_dir) / "matrix.resolved.json", ec);
  if (controllers && !o.figure.empty() && o.figure != "controller_structures") {
    throw InputError(o.sweep_dir + ": --figure " + o.figure + "; a learn controller report folder has one figure, "
                     "controller_structures");
  }
  if (!o.list && !controllers) {
    // The folder checks need no Python, so their messages do not depend on it being there;
    // sweep_plot.py repeats them (it can be run on its own) and checks everything else.
    const fs::path dir = o.sweep_dir;
    if (!fs::is_directory(dir, ec)) throw InputError(o.sweep_dir + ": not a sweep folder (no such directory)");
    if (!fs::is_regular_file(dir / "matrix.resolved.json", ec)) {
      throw InputError(o.sweep_dir + ": not a sweep folder (no matrix.resolved.json; clothmpc sweep writes it)");
    }
    if (!fs::is_regular_file(dir / "results.csv", ec)) {
      throw InputError(o.sweep_dir + ": no results.csv (clothmpc sweep writes it next to matrix.resolved.json)");
    }
  }
  const fs::path script =
      ProjectDir() / "tools" / "plot" / (controllers ? "controller_structures_plot.py" : "sweep_plot.py");
  if (!fs::is_regular_file(script, ec)) {
    throw RuntimeError(script.string() + " not found (set CLOTHMPC_PROJECT_DIR to the project)");
  }
  std::vector<std::string> args;
  if (o.list) {
    args.push_back("--list");
  } else {
    args.push_back(o.sweep_dir);
    if (!o.figure.empty() && !controllers) args.insert(args.end(), {"--figure", o.figure});
    if (!o.out.empty()) args.insert(args.end(), {"--out", o.out});
  }
  const ScriptRun r = RunPlotScript(script, args);
  switch (r.outcome) {
    case ScriptRun::Outcome::kOk:
      return 0;
    case ScriptRun::Outcome::kScriptMissing:
      break;  // checked above
    case ScriptRun::Outcome::kNoInterpreter:
      std::cerr << "clothmpc plot: no Python interpreter " << r.python
                << (r.spawn_error.empty() ? "; set $CLOTHMPC_PYTHON\n"
                                          : " (" + r.spawn_error + "); set $CLOTHMPC_PYTHON or install python3-matplotlib\n");
      return 1;
    case ScriptRun::Outcome::kExited:
      // The script has printed its one-line reason; the status says whose fault it is.
      if (r.status == kScriptBadInput) return 2;
      if (r.status == kScriptMissingModule) return 1;  // the script named the module and the remedy
      std::cerr << "clothmpc plot: " << r.python << " " << script.string() << " exited with status " << r.status << "\n";
      return 1;
    case ScriptRun::Outcome::kSignalled:
      std::cerr << "clothmpc plot: " << r.python << " " << script.string() << " was killed by signal " << r.status << "\n";
      return 1;
  }
  return 1;
}

}  // namespace clothmpc::app
