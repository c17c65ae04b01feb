// The one exported symbol of solver/sqp.
#include "sqp_solver.h"

namespace {

// The component entry ("plugin" is stripped by the host before it validates).
constexpr const char kSchema[] = R"json({
  "type": "object",
  "description": "SQP for the condensed MPC problem: exact Lagrangian Hessian factored per variable group (GROUP_SEPARABLE: one 2Hp x 2Hp Cholesky per axis), QP sub-problems by a dual active-set method on the Schur complement of the active rows (size Hp for the rigid link), warm-started from the last active set and multipliers, l1 merit line search with a second-order correction. time_limit_s and should_stop() are checked between iterations and at every active-set change.",
  "additionalProperties": false,
  "properties": {
    "tol": {
      "type": "number", "exclusiveMinimum": 0, "exclusiveMaximum": 1, "default": 1e-10,
      "description": "Tolerance on the scaled KKT residual: stationarity relative to the gradient scale max(|grad f|, |J' lambda|), constraint violation in the rows' own units (m^2 for the rigid link) relative to max(1, |bound|), complementarity of the inequality rows. ACCEPTABLE below max(tol, 0.1 sqrt(tol)) when the iteration cannot go further."
    },
    "max_iter": {
      "type": "integer", "minimum": 0, "maximum": 1000000, "default": 50,
      "description": "SQP iterations (QP sub-problems); status MAX_ITER when reached."
    },
    "hessian": {
      "type": "string", "enum": ["exact", "objective"], "default": "exact",
      "description": "exact: the host's Lagrangian Hessian with the current multipliers (regularised, or the objective's block, where a block is not positive definite); objective: the objective's Hessian only, ignoring the constraint curvature (with HESSIAN_CONSTANT it is factored once and kept across solves while it does not change)."
    },
    "active_set_warm_start": {
      "type": "boolean", "default": true,
      "description": "Start each QP from the last active set (the previous iteration's; for the first, the previous solve's plus the bounds the initial guess sits on) and, when the host gives no initial_multipliers, from the previous solve's multipliers. false: every QP starts from the equalities only and every solve from the host's data alone (no memory between solves)."
    }
  }
})json";

}  // namespace

CLOTHMPC_EXPORT_SOLVER(clothmpc::solver_sqp::SqpSolver, "solver/sqp", "0.1.0",
                       "Structure-exploiting SQP (per-axis Cholesky, Schur-complement dual "
                       "active-set QP, warm start)",
                       kSchema)
