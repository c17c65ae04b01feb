// `clothmpc sweep`: the entry point. It parses the options, reads and resolves the matrix
// (sweep/matrix, sweep/plan), then collects, prints the plan, or hands the runs to a backend
// (sweep/local_pool, sweep/slurm_backend); an array task of the Slurm backend enters here too.
#include "sweep_command.h"

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <vector>

#include <nlohmann/json.hpp>

#include "plot_command.h"
#include "sweep/local_pool.h"
#include "sweep/matrix.h"
#include "sweep/options.h"
#include "sweep/plan.h"
#include "sweep/results.h"
#include "sweep/slurm_backend.h"

namespace clothmpc::app {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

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

int SweepCommand(int argc, char** argv, int first) {
  const sweep::Options o = sweep::ParseOptions(argc, argv, first);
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
    std::string dir = out.string();
    char plot[] = "plot";
    char* args[] = {argv[0], plot, dir.data(), nullptr};
    return PlotCommand(3, args, 2);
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
