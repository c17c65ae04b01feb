// The Slurm backend of `clothmpc sweep`: the runs still to do become one job array (job.sh,
// tasks.txt) submitted with sbatch; each array task is `clothmpc sweep --task DIR INDEX`, which
// runs its one run through the local pool's code, so both backends write the same files.
#ifndef CLOTHMPC_SWEEP_SLURM_BACKEND_H_
#define CLOTHMPC_SWEEP_SLURM_BACKEND_H_

#include <filesystem>
#include <string>
#include <vector>

#include "clothmpc/sweep/matrix.h"
#include "clothmpc/sweep/options.h"
#include "clothmpc/sweep/plan.h"

namespace clothmpc::sweep {

/// Returns the executable `name` as execvp would find it on $PATH, or "" when there is none.
std::filesystem::path FindOnPath(const std::string& name);

/// Checks that sbatch (and, with `wait`, squeue) is on PATH, before anything is read or written.
/// @throws InputError naming the missing command and PATH.
void CheckSlurmCommands(bool wait);

/// Refuses a sweep folder whose last Slurm job (DIR/slurm/job_id) squeue still lists: its tasks
/// would write the same run folders. Skipped when there is no job_id or no squeue.
/// @throws InputError naming the job.
void CheckNoActiveJob(const std::filesystem::path& out);

/// Writes matrix.resolved.json and the folders of the runs still to do, DIR/slurm/{job.sh,
/// tasks.txt, array/<i> -> ../../runs/<hash>}, submits job.sh with `sbatch --parsable` and writes
/// DIR/slurm/job_id. With --wait, polls squeue until the array is gone, then collects.
/// Returns 0 when submitted (with --wait: Collect's status).
/// @throws InputError for a DIR or binary path job.sh cannot hold (nothing written);
///         RuntimeError when sbatch or squeue fails.
int SubmitSlurm(const Matrix& m, const std::vector<Run>& runs, const std::filesystem::path& out, const Options& o);

/// One array task: runs the run folder on line `index` of DIR/slurm/tasks.txt as the local pool
/// runs one (stderr.txt, failed.json). Returns 0 when it finished, 1 when it failed.
/// @throws InputError when tasks.txt has no such line or the run folder was not prepared.
int RunSlurmTask(const std::filesystem::path& dir, int index, double time_limit_s);

}  // namespace clothmpc::sweep

#endif  // CLOTHMPC_SWEEP_SLURM_BACKEND_H_
