// The matrix file of `clothmpc sweep` (format clothmpc-sweep/1): reading and validating it.
#ifndef CLOTHMPC_SWEEP_MATRIX_H_
#define CLOTHMPC_SWEEP_MATRIX_H_

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace clothmpc::sweep {

inline constexpr const char* kFormat = "clothmpc-sweep/1";

/// One axis: a JSON pointer into the run config and the values it takes.
struct Axis {
  std::string pointer;
  nlohmann::json values;  // non-empty array
};

/// A validated matrix file; paths absolute unless noted.
struct Matrix {
  std::filesystem::path file;  // as given (error messages)
  std::filesystem::path dir;   // absolute folder of the file
  std::string name;
  std::filesystem::path base;
  nlohmann::json set = nlohmann::json::object();
  std::vector<Axis> axes;
  std::vector<std::vector<int>> groups;  // axis indices; crossed in this order, first outermost
  int repetitions = 1;
  bool has_seed0 = false;
  int64_t seed0 = 0;
  nlohmann::json definition;  // the file's content (compared on resume)
  int64_t points = 1;          // the points of the crossed groups (each zip group counts once)
  int64_t runs() const { return points * repetitions; }
};

/// The most runs one matrix may make. Every run's config is resolved and validated before the
/// first starts (about 3 ms each: 100 runs of sim_lin in 0.27 s), and each run is a closed loop
/// of seconds to minutes: a larger matrix is a typo (one more axis, values in the wrong unit) or
/// belongs in several.
constexpr int64_t kMaxSweepRuns = 10000;

/// Reads and validates `file` (keys, pointers, zip groups, repetitions, at most kMaxSweepRuns
/// runs; not the run configs, which sweep::Resolve validates).
/// @throws InputError `file: /pointer = value; what is allowed` for the first bad value.
Matrix ReadMatrix(const std::filesystem::path& file);

/// Returns `m.file: pointer = value; allowed`, the form of every matrix error.
std::string Issue(const Matrix& m, const std::string& pointer, const nlohmann::json& value,
                  const std::string& allowed);

}  // namespace clothmpc::sweep

#endif  // CLOTHMPC_SWEEP_MATRIX_H_
