// What a sweep folder holds besides the runs' own files: matrix.resolved.json, results.csv
// (rebuilt from the run folders, never appended) and the status of each run folder.
#ifndef CLOTHMPC_SWEEP_RESULTS_H_
#define CLOTHMPC_SWEEP_RESULTS_H_

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "clothmpc/sweep/matrix.h"
#include "clothmpc/sweep/plan.h"

namespace clothmpc::sweep {

/// Returns true when the run folder holds kpis.json (written last by `clothmpc run`).
bool Finished(const Run& r);

/// How many runs of a plan are done (kpis.json), failed (failed.json) and neither.
struct Counts {
  int done = 0;
  int failed = 0;
  int unfinished = 0;
};
Counts CountRuns(const std::vector<Run>& runs);

/// Rebuilds `out`/results.csv from the run folders (one row per run, in plan order).
void WriteResults(const std::filesystem::path& out, const Matrix& m, const std::vector<Run>& runs);

/// Returns the content of matrix.resolved.json (the matrix and every run's hash, point, seed).
nlohmann::json MatrixResolved(const Matrix& m, const std::vector<Run>& runs);

/// Creates `out`/runs and writes `out`/matrix.resolved.json (both backends, before any run).
/// @throws RuntimeError when the folder cannot be created or written.
void WriteSweepFolder(const std::filesystem::path& out, const Matrix& m, const std::vector<Run>& runs);

/// Checks that `out` may receive this matrix's sweep: it does not exist, is empty, or holds
/// the same matrix (any matrix with `resume`). @throws InputError otherwise.
void CheckSweepFolder(const std::filesystem::path& out, const Matrix& m, bool resume);

/// `clothmpc sweep MATRIX --collect`: rebuilds results.csv and prints the done, failed and
/// unfinished counts. Returns 0 when every run is done, else 1.
/// @throws InputError when `out` holds no sweep of this matrix.
int Collect(const std::filesystem::path& out, const Matrix& m, const std::vector<Run>& runs);

}  // namespace clothmpc::sweep

#endif  // CLOTHMPC_SWEEP_RESULTS_H_
