#include "plot_command.h"

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "clothmpc/common/error.h"
#include "clothmpc/common/paths.h"

extern char** environ;

namespace clothmpc::app {
namespace {

namespace fs = std::filesystem;

// Exit statuses of tools/plot/sweep_plot.py.
constexpr int kScriptBadInput = 2;
constexpr int kScriptMissingModule = 3;

const char* kHelp =
    "usage: clothmpc plot SWEEP_DIR [--out DIR] [--figure NAME]\n"
    "       clothmpc plot --list\n"
    "\n"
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
    "figure needs, no finished run.\n";

struct Options {
  std::string sweep_dir;
  std::string out;
  std::string figure;
  bool list = false;
  bool help = false;
};

Options ParseOptions(int argc, char** argv, int first) {
  Options o;
  std::vector<std::string> positional;
  for (int i = first; i < argc; ++i) {
    const std::string s = argv[i];
    auto value = [&](const std::string& flag) {
      if (i + 1 >= argc) throw InputError(flag + " needs a value; see clothmpc plot --help");
      return std::string(argv[++i]);
    };
    if (s == "--help" || s == "-h") {
      o.help = true;
    } else if (s == "--out") {
      o.out = value(s);
    } else if (s.rfind("--out=", 0) == 0) {
      o.out = s.substr(6);
    } else if (s == "--figure") {
      o.figure = value(s);
    } else if (s.rfind("--figure=", 0) == 0) {
      o.figure = s.substr(9);
    } else if (s == "--list") {
      o.list = true;
    } else if (!s.empty() && s[0] == '-') {
      throw InputError("unknown option " + s + "; see clothmpc plot --help");
    } else {
      positional.push_back(s);
    }
  }
  if (o.help || o.list) return o;
  if (positional.size() != 1) throw InputError("clothmpc plot takes exactly one SWEEP_DIR; see --help");
  o.sweep_dir = positional[0];
  return o;
}

std::string Python() {
  if (const char* env = std::getenv("CLOTHMPC_PYTHON"); env != nullptr && *env != '\0') return env;
  // Debian's interpreter has python3-matplotlib; a pyenv python3 first on PATH usually not.
  if (::access("/usr/bin/python3", X_OK) == 0) return "/usr/bin/python3";
  return "python3";
}

}  // namespace

int PlotCommand(int argc, char** argv, int first) {
  const Options o = ParseOptions(argc, argv, first);
  if (o.help) {
    std::cout << kHelp;
    return 0;
  }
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
  const std::string python = Python();
  std::vector<std::string> args = {python, script.string()};
  if (o.list) {
    args.push_back("--list");
  } else {
    args.push_back(o.sweep_dir);
    if (!o.figure.empty() && !controllers) args.insert(args.end(), {"--figure", o.figure});
    if (!o.out.empty()) args.insert(args.end(), {"--out", o.out});
  }
  std::vector<char*> cargv;
  for (std::string& a : args) cargv.push_back(a.data());
  cargv.push_back(nullptr);
  std::cout.flush();
  std::fflush(stdout);
  pid_t pid = 0;
  const int rc = ::posix_spawnp(&pid, python.c_str(), nullptr, nullptr, cargv.data(), environ);
  if (rc != 0) {
    std::cerr << "clothmpc plot: no Python interpreter " << python << " (" << std::strerror(rc)
              << "); set $CLOTHMPC_PYTHON or install python3-matplotlib\n";
    return 1;
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (WIFEXITED(status)) {
    const int code = WEXITSTATUS(status);
    if (code == 0) return 0;
    // The script has printed its one-line reason; the status says whose fault it is.
    if (code == kScriptBadInput) return 2;
    if (code == kScriptMissingModule) return 1;  // the script named the module and the remedy
    if (code == 127) {
      std::cerr << "clothmpc plot: no Python interpreter " << python << "; set $CLOTHMPC_PYTHON\n";
      return 1;
    }
    std::cerr << "clothmpc plot: " << python << " " << script.string() << " exited with status " << code << "\n";
    return 1;
  }
  std::cerr << "clothmpc plot: " << python << " " << script.string() << " was killed by signal "
            << (WIFSIGNALED(status) ? WTERMSIG(status) : 0) << "\n";
  return 1;
}

}  // namespace clothmpc::app
