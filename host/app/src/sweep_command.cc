// `clothmpc sweep MATRIX.json`: runs a matrix of experiments (a base config crossed or zipped
// over JSON-pointer axes, with seeded repetitions) as separate `clothmpc run` processes, one
// folder per run named by a hash of what determines its result, resumable after any kill, and
// collects every run's KPIs into results.csv (rebuilt from the run folders, never appended).
// The runs go to a local process pool or, with --backend slurm, to a Slurm job array; the
// pieces are the package host/sweep (matrix, plan, results, local_pool, slurm_backend); this
// command reads the flags, then the matrix (every run config is validated before the first run
// starts), then collects, prints the plan, or hands the runs to a backend; an array task of
// the Slurm backend enters here too.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "clothmpc/common/error.h"
#include "clothmpc/sweep/local_pool.h"
#include "clothmpc/sweep/matrix.h"
#include "clothmpc/sweep/plan.h"
#include "clothmpc/sweep/results.h"
#include "clothmpc/sweep/slurm_backend.h"
#include "commands.h"

namespace clothmpc::app {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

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
void CheckCombinations(const sweep::Options& o) {
  if (o.task) {
    if (!o.matrix.empty() || o.collect || o.dry_run || o.resume || o.wait || !o.sbatch_args.empty() ||
        !o.out.empty() || o.jobs_given || o.backend != sweep::Backend::kLocal) {
      throw InputError("clothmpc sweep --task DIR INDEX takes only --time-limit-s (it is one task of job.sh)");
    }
    return;
  }
  if (o.matrix.empty()) throw InputError("clothmpc sweep needs a MATRIX file; see --help");
  if (o.collect && (o.dry_run || o.resume || o.wait || !o.sbatch_args.empty() || o.jobs_given ||
                    o.time_limit_s > 0 || o.backend != sweep::Backend::kLocal)) {
    throw InputError("clothmpc sweep MATRIX --collect takes only --out DIR; see --help");
  }
  if (o.backend != sweep::Backend::kSlurm && (o.wait || !o.sbatch_args.empty())) {
    throw InputError(std::string(o.wait ? "--wait" : "--sbatch-arg") + " needs --backend slurm; see --help");
  }
}

// Reads the parsed command line of `clothmpc sweep` (SweepSpec) and checks its values and
// combinations; throws InputError naming the option, its value and what is allowed.
sweep::Options ReadOptions(const ParsedArgs& p) {
  sweep::Options o;
  if (p.Has("-j")) {
    o.jobs = ParseInt("-j", p.Get("-j"), 1, 1024);
    o.jobs_given = true;
  }
  o.resume = p.Has("--resume");
  o.dry_run = p.Has("--dry-run");
  o.out = p.Get("--out");
  if (p.Has("--time-limit-s")) {
    const std::string v = p.Get("--time-limit-s");
    char* end = nullptr;
    o.time_limit_s = std::strtod(v.c_str(), &end);
    if (v.empty() || *end != '\0' || !(o.time_limit_s > 0)) {
      throw InputError("--time-limit-s " + v + ": expected a number of seconds > 0");
    }
  }
  if (p.Has("--backend")) {
    const std::string v = p.Get("--backend");
    if (v != "local" && v != "slurm") throw InputError("--backend " + v + ": expected local or slurm");
    o.backend = v == "slurm" ? sweep::Backend::kSlurm : sweep::Backend::kLocal;
  }
  for (const std::string& v : p.All("--sbatch-arg")) {
    if (v.empty()) throw InputError("--sbatch-arg \"\": expected an sbatch option such as --partition=cpu");
    o.sbatch_args.push_back(v);
  }
  o.wait = p.Has("--wait");
  o.collect = p.Has("--collect");
  o.plot = p.Has("--plot");
  if (p.Has("--task")) {
    const std::vector<std::string> task = p.All("--task");
    o.task = true;
    o.task_dir = task[0];
    o.task_index = ParseInt("--task " + o.task_dir.string(), task[1], 0, 1 << 30);
  }
  if (p.positional().size() > 1) throw InputError("clothmpc sweep takes exactly one MATRIX file; see --help");
  if (!p.positional().empty()) o.matrix = p.positional()[0];
  CheckCombinations(o);
  if (o.jobs == 0) o.jobs = std::max(1u, std::thread::hardware_concurrency());
  return o;
}

// --dry-run: the plan as JSON on stdout; nothing is written.
void PrintPlan(const sweep::Matrix& m, const std::vector<sweep::Run>& runs, const fs::path& out) {
  json list = json::array();
  for (const sweep::Run& r : runs) {
    list.push_back({{"index", r.index}, {"hash", r.hash}, {"point", r.point}, {"seed", r.seed},
                    {"folder", r.folder.string()}, {"status", sweep::Finished(r) ? "done" : "todo"}});
  }
  const json plan = {{"name", m.name}, {"out", out.string()}, {"total", static_cast<int>(runs.size())},
                     {"runs", list}};
  std::cout << plan.dump(2) << "\n";
}

}  // namespace

const CommandSpec& SweepSpec() {
  static const CommandSpec spec = {
      "sweep",
      "a matrix of runs (local pool or Slurm), resumable, results.csv",
      {{"MATRIX.json",
        {"-j", "--resume", "--out", "--time-limit-s", "--dry-run", "--backend", "--sbatch-arg", "--wait", "--plot"},
        true},
       {"MATRIX.json --collect", {"--out", "--plot"}, true}},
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
      "runs are done, failed and unfinished.\n",
      {{"-j", "N", "at most N runs at once (default: the number of cores; slurm: the array's throttle)", false,
        {"--jobs"}},
       {"--resume", "", "skip the finished runs of DIR (also without it when DIR holds the sweep)"},
       {"--out", "DIR", "the sweep folder (default runs/sweeps/<name>)"},
       {"--time-limit-s", "S", "kill a run after S seconds (failed.json)"},
       {"--dry-run", "", "validate and print the plan as JSON; write nothing"},
       {"--backend", "local|slurm", "the local process pool (default) or a Slurm job array"},
       {"--sbatch-arg", "ARG", "passed to sbatch (--backend slurm)", true},
       {"--wait", "", "block until the Slurm array is done, then collect (--backend slurm)"},
       {"--collect", "", "rebuild results.csv from the run folders and count done, failed, unfinished"},
       {"--plot", "", "draw the matrix's figure (clothmpc plot DIR) once every run has finished"},
       {"--task", "DIR INDEX", "(internal) one array task of job.sh; takes only --time-limit-s", false, {}, 2}},
      "Exit status: 0 every run finished (slurm without --wait: submitted), 1 some failed or\n"
      "(--collect) unfinished, 2 bad input.\n"};
  return spec;
}

int SweepCommand(const ParsedArgs& args) {
  const sweep::Options o = ReadOptions(args);
  if (o.task) return sweep::RunSlurmTask(o.task_dir, o.task_index, o.time_limit_s);
  const bool slurm = o.backend == sweep::Backend::kSlurm;
  if (slurm && !o.dry_run) sweep::CheckSlurmCommands(o.wait);  // before anything is read or written
  const sweep::Matrix m = sweep::ReadMatrix(o.matrix);
  const fs::path out = o.out.empty() ? fs::path("runs") / "sweeps" / m.name : o.out;
  std::vector<sweep::Run> runs = sweep::Plan(m);
  // The count before the validation of every run's config, which takes about 3 ms a run.
  if (!o.dry_run) {
    std::printf("sweep %s: %lld runs (%lld points x %d repetition(s)); checking every run's config\n", m.name.c_str(),
                static_cast<long long>(m.runs()), static_cast<long long>(m.points), m.repetitions);
    std::fflush(stdout);
  }
  sweep::Resolve(m, runs, out);  // throws before anything is written
  // --plot: one command per figure (sweep, then `clothmpc plot DIR` when every run finished).
  auto then_plot = [&](int status) {
    if (!o.plot || status != 0 || (slurm && !o.wait && !o.collect)) return status;
    return PlotCommand(Parse(PlotSpec(), {out.string()}));
  };
  if (o.collect) return then_plot(sweep::Collect(out, m, runs));
  sweep::CheckSweepFolder(out, m, o.resume);
  if (o.dry_run) {
    PrintPlan(m, runs, out);
    return 0;
  }
  sweep::CheckNoActiveJob(out);
  return then_plot(slurm ? sweep::SubmitSlurm(m, runs, out, o) : sweep::RunLocal(m, runs, out, o));
}

}  // namespace clothmpc::app
