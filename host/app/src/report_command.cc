// `clothmpc report RUN_DIR`: reads the flags, computes the error decomposition with
// host/report (clothmpc/report/error_decomposition.h), prints and writes it, then plots it with
// tools/plot/run_report.py.
#include <filesystem>
#include <iostream>
#include <string>

#include "clothmpc/common/error.h"
#include "clothmpc/common/paths.h"
#include "clothmpc/report/error_decomposition.h"
#include "commands.h"
#include "python_script.h"

namespace clothmpc::app {
namespace {

namespace fs = std::filesystem;

enum class PlotMode { kAuto, kOff, kOn };

struct Options {
  fs::path run_dir;
  std::string corner = "both";
  PlotMode plot = PlotMode::kAuto;
  bool json = false;
};

Options ReadOptions(const ParsedArgs& p) {
  Options o;
  o.corner = p.Get("--corner", o.corner);
  report::ParseCorners(o.corner);  // refuses anything but left, right, both
  const bool plot_on = p.Has("--plot"), plot_off = p.Has("--no-plot");
  if (plot_on && plot_off) throw InputError("--plot and --no-plot exclude each other");
  o.plot = plot_on ? PlotMode::kOn : plot_off ? PlotMode::kOff : PlotMode::kAuto;
  o.json = p.Has("--json");
  if (p.positional().size() != 1) throw InputError("clothmpc report takes exactly one RUN_DIR; see --help");
  o.run_dir = p.positional()[0];
  return o;
}

// Runs tools/plot/run_report.py. Returns "" on success, else the one-line reason.
std::string Plot(const fs::path& run_dir, const std::string& corner) {
  const fs::path script = ProjectDir() / "tools" / "plot" / "run_report.py";
  const ScriptRun r = RunPlotScript(script, {run_dir.string(), "--corner", corner});
  switch (r.outcome) {
    case ScriptRun::Outcome::kOk:
      return "";
    case ScriptRun::Outcome::kScriptMissing:
      return "plot skipped: " + script.string() + " not found (set CLOTHMPC_PROJECT_DIR to the project)";
    case ScriptRun::Outcome::kNoInterpreter:
      if (!r.spawn_error.empty()) {
        return "plot skipped: no Python interpreter " + r.python + " (" + r.spawn_error +
               "); set $CLOTHMPC_PYTHON or install python3-matplotlib";
      }
      return "plot skipped: no Python interpreter " + r.python + "; set $CLOTHMPC_PYTHON";
    case ScriptRun::Outcome::kExited:
      if (r.status == kScriptMissingModule) {
        return "plot skipped: " + r.python + " lacks numpy or matplotlib (install python3-matplotlib, or set $CLOTHMPC_PYTHON)";
      }
      return "plot failed: " + r.python + " " + script.string() + " exited with status " + std::to_string(r.status);
    case ScriptRun::Outcome::kSignalled:
      break;
  }
  return "plot failed: " + r.python + " " + script.string() + " exited with status (signal)";
}

}  // namespace

const CommandSpec& ReportSpec() {
  static const CommandSpec spec = {
      "report",
      "the error decomposition of one run (paper Sec. V-F)",
      {{"RUN_DIR"}},
      "The error decomposition of the paper's Sec. V-F over one run folder (config.resolved.json,\n"
      "log.csv, kpis.json), per corner and axis (RMSE, max |e|, mean):\n"
      "  (a) MPC            ref - (desired TCP + offset); orientation: MPC output vs the reference\n"
      "  (b) robot          desired TCP - actual TCP; orientation: desired vs actual\n"
      "                     (orientation errors as positions over the rigid piece, tcp_offset_m)\n"
      "  (c) cloth+vision   (actual TCP + offset) - vision\n"
      "  (d) total          ref - vision               (a) + (b) + (c) = (d) row by row\n"
      "  (e) tracking       ref - y (KPI1's error)     (f) vision error  vision - y\n"
      "offset per corner = y - actual TCP position at the first row (a log without y_*, a real\n"
      "run's: the first vision sample instead, and no (e), (f)). Rows with NaN in an operand\n"
      "are left out of that difference and counted; (d), (e), (f) are also given outside the\n"
      "camera-blocking windows and outside every disturbance window of /disturbances.\n"
      "Writes RUN_DIR/report.json and report.md (atomically) and, unless --no-plot, report.png and\n"
      "report.pdf with tools/plot/run_report.py (python: $CLOTHMPC_PYTHON, else /usr/bin/python3,\n"
      "else python3 on PATH; needs numpy and matplotlib). Without python or matplotlib the plot is\n"
      "skipped with a warning (exit 0); with --plot that is a failure (exit 1).\n",
      {{"--corner", "C", "left, right or both (default): the corners printed, written to report.md\nand plotted (report.json: both)"},
       {"--no-plot", "", "write no report.png / report.pdf"},
       {"--plot", "", "the plot is required: without python or matplotlib exit 1"},
       {"--json", "", "print report.json instead of the tables"}},
      ""};
  return spec;
}

int ReportCommand(const ParsedArgs& args) {
  const Options opt = ReadOptions(args);
  const fs::path dir = opt.run_dir;
  const report::ErrorDecomposition decomposition = report::DecomposeRun(dir);
  report::WriteReport(dir, decomposition, report::ParseCorners(opt.corner));
  if (opt.json) {
    std::cout << report::ToJson(decomposition).dump(2) << "\n";
  } else {
    std::cout << report::ToText(decomposition, report::ParseCorners(opt.corner));
  }
  std::string plot_error;
  if (opt.plot != PlotMode::kOff) plot_error = Plot(dir, opt.corner);
  std::ostream& info = opt.json ? std::cerr : std::cout;
  if (!plot_error.empty()) {
    std::cerr << (opt.plot == PlotMode::kOn ? "clothmpc report: " : "clothmpc report: warning: ") << plot_error << "\n";
  }
  if (!opt.json) {
    info << "  wrote " << dir.string() << "/{report.json, report.md"
         << (opt.plot != PlotMode::kOff && plot_error.empty() ? ", report.png, report.pdf" : "") << "}\n";
  }
  return !plot_error.empty() && opt.plot == PlotMode::kOn ? 1 : 0;
}

}  // namespace clothmpc::app
