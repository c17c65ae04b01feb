// solver/sqp: a structure-exploiting SQP method for the condensed MPC problem (docs/method.md
// §2.1): min f(w) s.t. var_lb <= w <= var_ub, con_lb <= g(w) <= con_ub.
//
// Each iteration evaluates the Lagrangian Hessian W = ∇²f + Σ λ_i ∇²g_i (or ∇²f only), factors
// it block by block in the problem's variable groups (GROUP_SEPARABLE: one 2Hp x 2Hp block per
// axis for the MPC), solves the QP sub-problem (box + linearised rows) with the dual active-set
// method of block_qp.h warm-started from the last active set, and steps along the QP direction
// with an ℓ1 merit line search (with a second-order correction against the Maratos effect of
// the curved rigid-link constraint, also applied to an accepted full step that leaves the link
// far from its length).
//
// Stopping rule, on the scaled KKT residual (all three terms <= tol):
//   stationarity  max_j |r_j| / σ over the variables not at a bound with a multiplier of the
//                 right sign, r = ∇f + J'λ, σ = max(‖∇f‖∞, ‖J'λ‖∞, ‖W w‖∞): a relative
//                 gradient residual (the MPC's costs are ~1e-6..1e-3, so absolute measures say
//                 nothing). ‖W w‖∞ is the size of the terms that cancel in ∇f = H w + g: when
//                 the optimum is unconstrained (∇f -> 0), or the tracking is perfect (f ~ 0),
//                 a gradient at their rounding level counts as zero;
//   feasibility   max_i violation_i / max(1, |violated bound|) (absolute in the rows' units:
//                 m² for the rigid link);
//   complementarity  for each inequality row, min(|λ_i| ‖J_i‖∞ / σ, slack_i / max(1, |bound|)),
//                 and |λ_i| ‖J_i‖∞ / σ for a multiplier of the wrong sign.
// The box always holds exactly: every iterate is projected into it.
#ifndef CLOTHMPC_PLUGINS_SOLVER_SQP_SQP_SOLVER_H_
#define CLOTHMPC_PLUGINS_SOLVER_SQP_SQP_SOLVER_H_

#include <vector>

#include "block_qp.h"
#include "clothmpc/sdk/plugin.h"
#include "settings.h"
#include "solve_stats.h"

namespace clothmpc::solver_sqp {

/// The vectors of one solve's iterate and QP data, kept by the solver so that a solve of the
/// same size allocates nothing (every one is re-initialised at the start of a solve).
struct RunBuffers {
  std::vector<double> w, w_trial, w_soc, grad, r;
  std::vector<double> g, g_trial, g_soc, jd, lambda, lambda_qp;
  std::vector<double> zeros, row_inf;
  std::vector<double> bound_lo, bound_hi, row_lo, row_hi;
  std::vector<int32_t> groups_key;
  std::vector<ActiveItem> warm, last_active;
  MatrixXd block;
  VectorXd correction, hess_w, jtl;
};

/// Solves clothmpc problems; keeps the last multipliers and active set for the next solve.
/// Called from one thread at a time (ABI contract).
class SqpSolver final : public sdk::Solver {
 public:
  /// Reads `tol`, `max_iter`, `hessian`, `active_set_warm_start`.
  /// @throws sdk::Error naming the key on an unknown key or a bad value.
  SqpSolver(const nlohmann::json& config, const sdk::Context& context);

  /// Fills every field of `solution`. Non-convergence, time limits and cancellation are
  /// statuses; throws sdk::Error only for a malformed problem/solution or a failing host
  /// callback.
  void DoSolve(const clothmpc_problem& problem, clothmpc_solution& solution) override;

  const SolveStats& last_stats() const { return stats_; }
  const SqpSettings& settings() const { return settings_; }

 private:
  SqpSettings settings_;
  SolveStats stats_;

  // Warm-start memory of the last converged solve (cleared by any other outcome).
  int memory_n_ = -1, memory_m_ = -1;
  std::vector<double> memory_lambda_;
  std::vector<ActiveItem> memory_active_;

  // The factor of a Hessian that does not change (∇²f with HESSIAN_CONSTANT when λ plays no
  // part) is kept across solves while the host's matrix stays bit-identical.
  std::vector<double> cached_hessian_;
  std::vector<int32_t> cached_groups_;
  // The last var_group whose Hessian was found block-diagonal (GROUP_SEPARABLE verified).
  std::vector<int32_t> verified_groups_;

  std::vector<double> jac_, hess_, hess_obj_;  // work buffers
  RunBuffers run_;
  Partition partition_;
  // The var_group partition_ was built from (empty: a single dense group), so that a solve
  // with the same grouping keeps it.
  std::vector<int32_t> partition_groups_;
  BlockCholesky chol_;
  DualActiveSetQp qp_;
};

}  // namespace clothmpc::solver_sqp

#endif  // CLOTHMPC_PLUGINS_SOLVER_SQP_SQP_SOLVER_H_
