// solver/nlopt: the condensed MPC problem (docs/method.md §2.1) solved by an NLopt algorithm,
// SLSQP by default (the SciPy comparison of docs/method.md §8).
#ifndef CLOTHMPC_PLUGINS_SOLVER_NLOPT_NLOPT_SOLVER_H_
#define CLOTHMPC_PLUGINS_SOLVER_NLOPT_NLOPT_SOLVER_H_

#include <cstdint>
#include <vector>

#include <nlopt.h>

#include "clothmpc/sdk/plugin.h"
#include "settings.h"

namespace clothmpc::solver_nlopt {

/// Why the objective callback forced NLopt to stop.
enum class StopReason { kNone, kCancelled, kWallTime, kError };

/// Maps NLopt's result to the ABI status. `feasible`: the returned point meets the constraint
/// tolerance; `first_order_ok`: it is also stationary to the plug-in's tolerance (NLopt's
/// tolerance results certify neither). Feasible but loosely stationary = ACCEPTABLE.
/// A stop the plug-in forced (`stop` != kNone) decides the status whatever NLopt returned.
clothmpc_solve_status ToSolveStatus(nlopt_result result, bool feasible, bool first_order_ok,
                                    StopReason stop);

/// Solves clothmpc problems with a fresh nlopt_opt per solve (creating one costs
/// microseconds, and the problem size may change between solves). Called from one thread at
/// a time (ABI contract).
class NloptSolver final : public sdk::Solver {
 public:
  /// @throws sdk::Error naming the key when a setting or algorithm name is not valid.
  NloptSolver(const nlohmann::json& config, const sdk::Context& context);

  /// Fills every field of `solution`. `iterations` counts objective evaluations (NLopt has
  /// no common notion of an iteration); multipliers are least-squares estimates from the
  /// stationarity condition at the returned point (NLopt does not report them).
  /// @throws sdk::Error when the algorithm cannot handle the problem (equality constraints
  /// for mma/ccsaq, infinite bounds for isres, ...) or a host callback fails.
  void DoSolve(const clothmpc_problem& problem, clothmpc_solution& solution) override;
  /// NLopt's algorithms use gradients only.
  bool NeedsHessian() const override { return false; }

 private:
  NloptSettings settings_;
  const Algorithm* algorithm_;
  const Algorithm* local_;
  uint64_t seed_;
};

}  // namespace clothmpc::solver_nlopt

#endif  // CLOTHMPC_PLUGINS_SOLVER_NLOPT_NLOPT_SOLVER_H_
