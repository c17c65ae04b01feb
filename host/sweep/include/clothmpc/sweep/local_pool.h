// Runs of a sweep as `clothmpc run` child processes (fork/exec of this binary), at most N at
// once, each killed past the time limit and given failed.json when it does not finish. The
// local backend runs its whole plan through it; a Slurm array task runs its one run through it.
#ifndef CLOTHMPC_SWEEP_LOCAL_POOL_H_
#define CLOTHMPC_SWEEP_LOCAL_POOL_H_

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "clothmpc/sweep/matrix.h"
#include "clothmpc/sweep/options.h"
#include "clothmpc/sweep/plan.h"

namespace clothmpc::sweep {

/// What the pool needs of a run: its folder (holding run.config.json when it is launched) and
/// what failed.json repeats.
struct PoolRun {
  int index = 0;
  std::string hash;
  nlohmann::json point;
  int64_t seed = 0;
  std::filesystem::path folder;
};
PoolRun ToPoolRun(const Run& r);

/// Creates the run folder and writes point.json and run.config.json; removes an old failed.json.
void PrepareRunFolder(const Run& r);

struct PoolOptions {
  std::string name;         // the sweep's name, in messages
  int jobs = 1;             // at most this many runs at once
  double time_limit_s = 0;  // 0: none
  bool progress = true;     // progress lines on stderr (the failure lines are always printed)
  int total = 0;            // for the progress line: runs in the plan
  int skipped = 0;          // and those already finished
};

struct PoolCounts {
  int finished = 0;
  int failed = 0;
};

/// Runs `clothmpc run DIR/run.config.json --out DIR -q` for every run (stdout to /dev/null,
/// stderr to DIR/stderr.txt); a run that exits non-zero, crashes, exits 0 without kpis.json or
/// exceeds the time limit (SIGKILL) gets DIR/failed.json. `before_launch` is called right before
/// each launch, `after_each` after each run ends. Children die with the calling process.
/// @throws RuntimeError when fork, waitpid or a write fails.
PoolCounts RunPool(const std::vector<PoolRun>& runs, const PoolOptions& o,
                   const std::function<void(const PoolRun&)>& before_launch,
                   const std::function<void()>& after_each);

/// The local backend: writes matrix.resolved.json, runs every unfinished run of the plan in the
/// pool (results.csv rebuilt after each), prints the summary. Returns 0 when all finished, else 1.
int RunLocal(const Matrix& m, const std::vector<Run>& runs, const std::filesystem::path& out, const Options& o);

}  // namespace clothmpc::sweep

#endif  // CLOTHMPC_SWEEP_LOCAL_POOL_H_
