#include "options.h"

#include <algorithm>
#include <cstdlib>
#include <thread>

#include "clothmpc/common/error.h"

namespace clothmpc::app::sweep {
namespace {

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

Options ReadOptions(const ParsedArgs& p) {
  Options o;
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
    o.backend = v == "slurm" ? Backend::kSlurm : Backend::kLocal;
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

}  // namespace clothmpc::app::sweep
