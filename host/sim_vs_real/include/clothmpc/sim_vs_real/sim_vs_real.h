// Does the simulated scheme predict the real one? (`clothmpc sim-vs-real`, docs/recordings.md
// "Simulated against real"): for each of the authors' real closed-loop runs, the simulated scheme
// with that run's trajectory, Ts, Hp and W_V, the authors' LUT row for its Ts and a chosen cloth,
// on the deterministic clock; then the tracking error of both, computed by the same code on the
// same kind of signal, and clothmpc report's decomposition of both (host/report).
#ifndef CLOTHMPC_SIM_VS_REAL_SIM_VS_REAL_H_
#define CLOTHMPC_SIM_VS_REAL_SIM_VS_REAL_H_

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

namespace clothmpc::sim_vs_real {

/// What to compare, and where.
struct Request {
  std::vector<std::string> runs;  ///< experiment names, session/experiment, or run folders of the pack
  bool all = false;               ///< every run of the pack's closed_loop/index.csv instead
  std::filesystem::path cloth;    ///< the config whose /som is the simulated cloth
  std::filesystem::path config;   ///< the simulated scheme
  std::vector<std::string> sets;  ///< --set overrides of the simulated run
  std::filesystem::path out;
  int threads = 1;                ///< simulations at a time
  bool quiet = false;
};

/// A simulated run that failed.
struct Failure {
  std::string experiment, why;
};

struct Result {
  std::size_t compared = 0;  ///< the runs compared (their rows in report.md and report.csv)
  std::vector<Failure> failures;
};

/// Reads and checks everything first (nothing is written on bad input), runs the simulations not
/// done before in `out` (each `clothmpc run` in a child process, `threads` at a time), compares
/// each with its real run (OUT/<experiment>/{real,sim}/ with report.json, comparison.json) and
/// writes OUT/report.md and report.csv. Progress goes to stderr unless quiet.
/// @throws InputError for a bad flag value, config, index row or run; RuntimeError.
Result SimulateAndCompare(const Request& request);

}  // namespace clothmpc::sim_vs_real

#endif  // CLOTHMPC_SIM_VS_REAL_SIM_VS_REAL_H_
