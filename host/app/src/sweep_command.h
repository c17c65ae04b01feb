// `clothmpc sweep MATRIX.json`: runs a matrix of experiments (a base config crossed or zipped
// over JSON-pointer axes, with seeded repetitions) as separate `clothmpc run` processes, one
// folder per run named by a hash of what determines its result, resumable after any kill, and
// collects every run's KPIs into results.csv (rebuilt from the run folders, never appended).
#ifndef CLOTHMPC_APP_SWEEP_COMMAND_H_
#define CLOTHMPC_APP_SWEEP_COMMAND_H_

#include <cstdint>
#include <string_view>

namespace clothmpc::app {

/// Runs `clothmpc sweep` with the arguments argv[first..argc) (MATRIX and its options; it
/// parses them itself). Every run config is validated before the first run starts.
/// Returns the exit status: 0 when every run finished, 1 when any failed (each recorded in
/// DIR/runs/<hash>/failed.json; the others still run).
/// @throws InputError (exit 2, nothing written) for bad arguments, a bad matrix or a point
///         whose resolved config is invalid (`MATRIX: /axes/i/values/j (run k of N): ...`);
///         RuntimeError when writing the sweep folder fails.
int SweepCommand(int argc, char** argv, int first);

/// 64-bit FNV-1a of `bytes` continued from `h` (offset basis by default); the run hash.
uint64_t Fnv1a64(std::string_view bytes, uint64_t h = 14695981039346656037ull);

}  // namespace clothmpc::app

#endif  // CLOTHMPC_APP_SWEEP_COMMAND_H_
