// What one solve of solver/sqp did (no Eigen: the plug-in's entry and the tests that share
// objects with the host see it through sqp_entry.h).
#ifndef CLOTHMPC_PLUGINS_SOLVER_SQP_SOLVE_STATS_H_
#define CLOTHMPC_PLUGINS_SOLVER_SQP_SOLVE_STATS_H_

namespace clothmpc::solver_sqp {

/// The scaled KKT residual of a point (see sqp_solver.h).
struct KktResidual {
  double stationarity = 0.0;
  double feasibility = 0.0;
  double complementarity = 0.0;
  double max() const;
};

/// What the last solve did, beyond clothmpc_solution (for tests and benchmarks).
struct SolveStats {
  int iterations = 0;
  int qp_changes = 0;         ///< active-set changes summed over the QP sub-problems
  int hessian_fallbacks = 0;  ///< blocks factored as ∇²f or with a diagonal shift
  int second_order_corrections = 0;
  int backtracks = 0;
  int groups = 0;              ///< blocks the Hessian was factored in (1: dense)
  bool factor_reused = false;  ///< a constant Hessian's factor was kept from the last solve
  KktResidual kkt;             ///< at the returned point
};

}  // namespace clothmpc::solver_sqp

#endif  // CLOTHMPC_PLUGINS_SOLVER_SQP_SOLVE_STATS_H_
