// `clothmpc sweep MATRIX.json`: runs a matrix of experiments (a base config crossed or zipped
// over JSON-pointer axes, with seeded repetitions) as separate `clothmpc run` processes, one
// folder per run named by a hash of what determines its result, resumable after any kill, and
// collects every run's KPIs into results.csv (rebuilt from the run folders, never appended).
// The runs go to a local process pool or, with --backend slurm, to a Slurm job array; the
// pieces live in sweep/ (matrix, plan, results, local_pool, slurm_backend).
#ifndef CLOTHMPC_APP_SWEEP_COMMAND_H_
#define CLOTHMPC_APP_SWEEP_COMMAND_H_

namespace clothmpc::app {

/// Runs `clothmpc sweep` with the arguments argv[first..argc) (MATRIX and its options; it
/// parses them itself). Every run config is validated before the first run starts.
/// Returns the exit status: 0 when every run finished (slurm without --wait: when submitted),
/// 1 when any failed (each recorded in DIR/runs/<hash>/failed.json; the others still run) or,
/// with --collect, is unfinished.
/// @throws InputError (exit 2, nothing written) for bad arguments, a bad matrix, a point whose
///         resolved config is invalid (`MATRIX: /axes/i/values/j (run k of N): ...`) or, with
///         --backend slurm, no sbatch on PATH; RuntimeError when writing the sweep folder or
///         submitting fails.
int SweepCommand(int argc, char** argv, int first);

}  // namespace clothmpc::app

#endif  // CLOTHMPC_APP_SWEEP_COMMAND_H_
