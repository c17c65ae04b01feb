#include "options.h"

#include <algorithm>
#include <cstdlib>
#include <iostream>
#include <thread>

#include "clothmpc/common/error.h"

namespace clothmpc::app::sweep {
namespace {

const char* kSweepHelp =
    "usage: clothmpc sweep MATRIX.json [-j N] [--resume] [--out DIR] [--time-limit-s S] [--dry-run]\n"
    "                      [--backend local|slurm] [--sbatch-arg ARG]... [--wait]\n"
    "       clothmpc sweep MATRIX.json --collect [--out DIR] [--plot]\n"
    "\n"
    "Runs every point of a matrix file (format clothmpc-sweep/1):\n"
    "  {\"format\": \"clothmpc-sweep/1\", \"name\": \"hp\", \"base\": \"../sim_lin.json\",\n"
    "   \"set\": {\"/reference/extra_hold_s\": 0},             (optional, every run)\n"
    "   \"axes\": [{\"pointer\": \"/controller/ts_s\", \"values\": [0.01, 0.02]},\n"
    "            {\"pointer\": \"/solver\", \"values\": [{\"plugin\": \"solver/sqp\"}, ...]}],\n"
    "   \"zip\": [[\"/a\", \"/b\"]],   (optional: these axes advance together; groups are crossed)\n"
    "   \"repetitions\": 1, \"seed0\": 0,   (optional: N runs per point, /seed = seed0 + i)\n"
    "   \"plot\": {\"figure\": \"...\"}}   (optional: read by clothmpc plot, not by the sweep)\n"
    "base and relative paths in values (trajectory files, plugin_path, *_file) resolve against\n"
    "the matrix file's folder. Every run config is validated before the first run starts.\n"
    "Each run is `clothmpc run` in its own process, at most N at once (default: the number of\n"
    "cores), into DIR/runs/<hash> (hash of the resolved config, plug-in versions, data files),\n"
    "with point.json, stderr.txt and, for a run that fails, crashes or exceeds --time-limit-s\n"
    "(killed), failed.json. DIR (default runs/sweeps/<name>) also receives matrix.resolved.json\n"
    "and results.csv (rebuilt from the run folders). Started again on the same DIR (or with\n"
    "--resume), finished runs (kpis.json) are skipped; failed and unfinished ones rerun.\n"
    "--dry-run validates and prints the plan as JSON; nothing is written. --plot draws the\n"
    "matrix's figure (clothmpc plot DIR) once every run has finished (local, --wait, --collect).\n"
    "\n"
    "--backend slurm validates and prepares the same run folders, then submits the runs still\n"
    "to do as one Slurm job array with sbatch: DIR/slurm/job.sh (one array task per run, at\n"
    "most N at once with -j N, --time from --time-limit-s, Slurm's output in the run folder as\n"
    "slurm.out), DIR/slurm/tasks.txt (array index -> run folder) and DIR/slurm/job_id. Each\n"
    "task does what the local pool does for one run. --sbatch-arg ARG passes ARG to sbatch\n"
    "(repeatable, e.g. --sbatch-arg=--partition=cpu); --wait blocks until the array is done,\n"
    "then collects. --collect rebuilds results.csv from the run folders and prints how many\n"
    "runs are done, failed and unfinished.\n"
    "(internal) clothmpc sweep --task DIR INDEX [--time-limit-s S] is one array task of job.sh.\n"
    "Exit status: 0 every run finished (slurm without --wait: submitted), 1 some failed or\n"
    "(--collect) unfinished, 2 bad input.\n";

int ParseInt(const std::string& option, const std::string& v, long lo, long hi) {
  char* end = nullptr;
  const long n = std::strtol(v.c_str(), &end, 10);
  if (v.empty() || *end != '\0' || n < lo || n > hi) {
    throw InputError(option + " " + v + ": expected an integer in [" + std::to_string(lo) + ", " +
                     std::to_string(hi) + "]");
  }
  return static_cast<int>(n);
}

// Combinations that would be silently ignored are errors, as unknown config keys are.
void CheckCombinations(const Options& o) {
  if (o.task) {
    if (!o.matrix.empty() || o.collect || o.dry_run || o.resume || o.wait || !o.sbatch_args.empty() ||
        !o.out.empty() || o.jobs_given || o.backend != Backend::kLocal) {
      throw InputError("clothmpc sweep --task DIR INDEX takes only --time-limit-s (it is one task of job.sh)");
    }
    return;
  }
  if (o.matrix.empty()) throw InputError("clothmpc sweep needs a MATRIX file; see --help");
  if (o.collect && (o.dry_run || o.resume || o.wait || !o.sbatch_args.empty() || o.jobs_given ||
                    o.time_limit_s > 0 || o.backend != Backend::kLocal)) {
    throw InputError("clothmpc sweep MATRIX --collect takes only --out DIR; see --help");
  }
  if (o.backend != Backend::kSlurm && (o.wait || !o.sbatch_args.empty())) {
    throw InputError(std::string(o.wait ? "--wait" : "--sbatch-arg") + " needs --backend slurm; see --help");
  }
}

}  // namespace

Options ParseOptions(int argc, char** argv, int first) {
  Options o;
  for (int i = first; i < argc; ++i) {
    const std::string s = argv[i];
    auto value = [&]() {
      if (i + 1 >= argc) throw InputError(s + " needs a value; see clothmpc sweep --help");
      return std::string(argv[++i]);
    };
    // --name=value spelling for the options whose value may itself start with "--".
    auto inline_value = [&](const std::string& name, std::string& v) {
      if (s.rfind(name + "=", 0) != 0) return false;
      v = s.substr(name.size() + 1);
      return true;
    };
    std::string v;
    if (s == "--help" || s == "-h") {
      std::cout << kSweepHelp;
      std::exit(0);
    } else if (s == "-j" || s == "--jobs" || (s.size() > 2 && s.compare(0, 2, "-j") == 0)) {
      v = s.size() > 2 && s != "--jobs" ? s.substr(2) : value();
      o.jobs = ParseInt(s, v, 1, 1024);
      o.jobs_given = true;
    } else if (s == "--resume") {
      o.resume = true;
    } else if (s == "--dry-run") {
      o.dry_run = true;
    } else if (s == "--out") {
      o.out = value();
    } else if (s == "--time-limit-s") {
      v = value();
      char* end = nullptr;
      o.time_limit_s = std::strtod(v.c_str(), &end);
      if (v.empty() || *end != '\0' || !(o.time_limit_s > 0)) {
        throw InputError("--time-limit-s " + v + ": expected a number of seconds > 0");
      }
    } else if (s == "--backend" || inline_value("--backend", v)) {
      if (s == "--backend") v = value();
      if (v != "local" && v != "slurm") throw InputError("--backend " + v + ": expected local or slurm");
      o.backend = v == "slurm" ? Backend::kSlurm : Backend::kLocal;
    } else if (s == "--sbatch-arg" || inline_value("--sbatch-arg", v)) {
      if (s == "--sbatch-arg") v = value();
      if (v.empty()) throw InputError("--sbatch-arg \"\": expected an sbatch option such as --partition=cpu");
      o.sbatch_args.push_back(v);
    } else if (s == "--wait") {
      o.wait = true;
    } else if (s == "--collect") {
      o.collect = true;
    } else if (s == "--plot") {
      o.plot = true;
    } else if (s == "--task") {
      o.task = true;
      o.task_dir = value();
      o.task_index = ParseInt("--task " + o.task_dir.string(), value(), 0, 1 << 30);
    } else if (!s.empty() && s[0] == '-') {
      throw InputError("unknown option " + s + "; see clothmpc sweep --help");
    } else if (o.matrix.empty()) {
      o.matrix = s;
    } else {
      throw InputError("clothmpc sweep takes exactly one MATRIX file; see --help");
    }
  }
  CheckCombinations(o);
  if (o.jobs == 0) o.jobs = std::max(1u, std::thread::hardware_concurrency());
  return o;
}

}  // namespace clothmpc::app::sweep
