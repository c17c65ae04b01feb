#include "settings.h"

#include "clothmpc/solvers/solver_options.h"

namespace clothmpc::solver_sqp {

sdk::OptionTable Options() {
  return solvers::SolverOptions("solver/sqp",
                                "SQP for the condensed MPC problem: exact Lagrangian Hessian "
                                "factored per variable group (GROUP_SEPARABLE: one 2Hp x 2Hp "
                                "Cholesky per axis), QP sub-problems by a dual active-set method on "
                                "the Schur complement of the active rows (size Hp for the rigid "
                                "link), warm-started from the last active set and multipliers, l1 "
                                "merit line search with a second-order correction. time_limit_s and "
                                "should_stop() are checked between iterations and at every "
                                "active-set change.")
      .Number("tol", 1e-10, "",
              "Tolerance on the scaled KKT residual: stationarity relative to the gradient "
              "scale max(|grad f|, |J' lambda|), constraint violation in the rows' own units "
              "(m^2 for the rigid link) relative to max(1, |bound|), complementarity of the "
              "inequality rows. ACCEPTABLE below max(tol, 0.1 sqrt(tol)) when the iteration "
              "cannot go further.")
      .Above(0).Below(1)
      .Integer("max_iter", 50,
               "SQP iterations (QP sub-problems); status MAX_ITER when reached.")
      .Min(0).Max(1000000)
      .Enum("hessian", "exact", {"exact", "objective"},
            "exact: the host's Lagrangian Hessian with the current multipliers (regularised, "
            "or the objective's block, where a block is not positive definite); objective: "
            "the objective's Hessian only, ignoring the constraint curvature (with "
            "HESSIAN_CONSTANT it is factored once and kept across solves while it does not "
            "change).")
      .Boolean("active_set_warm_start", true,
               "Start each QP from the last active set (the previous iteration's; for the "
               "first, the previous solve's plus the bounds the initial guess sits on) and, "
               "when the host gives no initial_multipliers, from the previous solve's "
               "multipliers. false: every QP starts from the equalities only and every solve "
               "from the host's data alone (no memory between solves).");
}

SqpSettings SqpSettings::FromJson(const nlohmann::json& config) {
  // Read in the order of the entry's keys, as the host lists them.
  const sdk::Entry read(sdk::TableOf<Options>(), config);
  SqpSettings s;
  s.active_set_warm_start = read.Boolean("active_set_warm_start");
  s.hessian = read.String("hessian") == "exact" ? HessianMode::kExact : HessianMode::kObjective;
  s.max_iter = read.Integer("max_iter");
  s.tol = read.Number("tol");
  return s;
}

}  // namespace clothmpc::solver_sqp
