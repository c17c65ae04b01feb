// The runs of a matrix: the points in plan order, each resolved and validated as `clothmpc run`
// would, hashed, and given its folder DIR/runs/<hash>.
#ifndef CLOTHMPC_SWEEP_PLAN_H_
#define CLOTHMPC_SWEEP_PLAN_H_

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "clothmpc/sweep/matrix.h"

namespace clothmpc::sweep {

/// One run of the plan.
struct Run {
  int index = 0;                 // 0-based, in plan order
  std::vector<int> value_index;  // per axis
  int repetition = 0;
  int64_t seed = 0;
  nlohmann::json point = nlohmann::json::object();  // axis pointer -> value
  nlohmann::json config;                            // the resolved config, paths absolute
  std::string hash;
  std::filesystem::path folder;
};

/// Returns every run of `m` in plan order: groups crossed (the first outermost), repetitions
/// innermost. Seeds, configs, hashes and folders are filled by Resolve.
std::vector<Run> Plan(const Matrix& m);

/// Resolves and validates every run (the matrix's /set and the point's axis values as --set
/// overrides of the base), hashes it and sets its folder `out`/runs/<hash>. Writes nothing.
/// @throws InputError `MATRIX: /axes/i/values/j (run k of N): ...` for the first bad run, or
///         for two runs that resolve to the same config.
void Resolve(const Matrix& m, std::vector<Run>& runs, const std::filesystem::path& out);

/// Returns the 64-bit FNV-1a of `bytes` continued from `h` (offset basis by default); the run hash.
uint64_t Fnv1a64(std::string_view bytes, uint64_t h = 14695981039346656037ull);

}  // namespace clothmpc::sweep

#endif  // CLOTHMPC_SWEEP_PLAN_H_
