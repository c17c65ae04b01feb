// The component entry of solver/sqp, read and checked (Options() also gives the schema).
#ifndef CLOTHMPC_PLUGINS_SOLVER_SQP_SETTINGS_H_
#define CLOTHMPC_PLUGINS_SOLVER_SQP_SETTINGS_H_

#include <nlohmann/json.hpp>

#include "clothmpc/sdk/options.h"

namespace clothmpc::solver_sqp {

/// The options of the component entry (sdk::TableOf<Options>() builds the table once): the
/// descriptor's name and schema, FromJson's checks, and the name every message starts with.
sdk::OptionTable Options();

/// Which Hessian the QP sub-problems use.
enum class HessianMode {
  kExact,     ///< the Lagrangian Hessian of f + λ'g (eval_hess_lag with the current λ)
  kObjective  ///< the objective's Hessian only (eval_hess_lag with λ = 0): no constraint curvature
};

/// Settings of one solver/sqp instance (defaults = the schema's defaults).
struct SqpSettings {
  double tol = 1e-10;  ///< on the scaled KKT residual (see SqpSolver)
  int max_iter = 50;   ///< SQP iterations (QP sub-problems)
  HessianMode hessian = HessianMode::kExact;
  /// Warm-start the QPs from the last active set and keep the last solve's multipliers and
  /// active set for the next solve; false: no memory between solves.
  bool active_set_warm_start = true;

  /// Reads a component entry; "plugin" is ignored, missing keys keep their defaults.
  /// @throws sdk::Error naming the key, its value and what is allowed.
  static SqpSettings FromJson(const nlohmann::json& config);
};

}  // namespace clothmpc::solver_sqp

#endif  // CLOTHMPC_PLUGINS_SOLVER_SQP_SETTINGS_H_
