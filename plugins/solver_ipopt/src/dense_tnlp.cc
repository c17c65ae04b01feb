#include "dense_tnlp.h"

#include <algorithm>

namespace clothmpc::solver_ipopt {

using Ipopt::Index;
using Ipopt::Number;

void DenseTnlp::Bind(const sdk::ProblemView& view, bool use_multipliers, Clock::time_point start,
                     double time_limit_s) {
  view_ = &view;
  use_multipliers_ = use_multipliers;
  has_deadline_ = time_limit_s > 0.0;
  if (has_deadline_) {
    deadline_ = start + std::chrono::duration_cast<Clock::duration>(
                            std::chrono::duration<double>(time_limit_s));
  }
  finalized_ = false;
  solver_return_ = Ipopt::UNASSIGNED;
  iterations_ = 0;
  stop_reason_ = StopReason::kNone;
  const size_t n = static_cast<size_t>(view.num_vars());
  x_.resize(n);
  lambda_.resize(static_cast<size_t>(view.num_constraints()));
  hessian_full_.resize(n * n);
}

bool DenseTnlp::get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag,
                             IndexStyleEnum& index_style) {
  n = view_->num_vars();
  m = view_->num_constraints();
  nnz_jac_g = n * m;
  nnz_h_lag = n * (n + 1) / 2;
  index_style = C_STYLE;
  return true;
}

bool DenseTnlp::get_bounds_info(Index n, Number* x_l, Number* x_u, Index m, Number* g_l,
                                Number* g_u) {
  // The host marks a missing bound with -/+HUGE_VAL, which Ipopt already reads as "none"
  // (anything beyond nlp_lower/upper_bound_inf = -/+1e19).
  const clothmpc_problem& p = view_->raw();
  std::copy(p.var_lb, p.var_lb + n, x_l);
  std::copy(p.var_ub, p.var_ub + n, x_u);
  if (m > 0) {
    std::copy(p.con_lb, p.con_lb + m, g_l);
    std::copy(p.con_ub, p.con_ub + m, g_u);
  }
  return true;
}

bool DenseTnlp::get_starting_point(Index n, bool init_x, Number* x, bool init_z, Number* z_L,
                                   Number* z_U, Index m, bool init_lambda, Number* lambda) {
  const clothmpc_problem& p = view_->raw();
  if (init_x) std::copy(p.initial_guess, p.initial_guess + n, x);
  // Ipopt asks for z and lambda only under warm_start_init_point = yes, which the solver sets
  // only when the host gave multipliers. The ABI carries no bound multipliers: zeros, which
  // Ipopt lifts to warm_start_mult_bound_push (this is what CasADi passes for lam_x0 = 0 in
  // the authors' MATLAB code, docs/method.md §2.1).
  if (init_z) {
    std::fill(z_L, z_L + n, 0.0);
    std::fill(z_U, z_U + n, 0.0);
  }
  if (init_lambda && m > 0) {
    if (use_multipliers_ && p.initial_multipliers != nullptr) {
      std::copy(p.initial_multipliers, p.initial_multipliers + m, lambda);
    } else {
      std::fill(lambda, lambda + m, 0.0);
    }
  }
  return true;
}

// Host callback failures throw sdk::Error; the solver sets RethrowNonIpoptException so that
// the message reaches the host instead of being folded into NonIpopt_Exception_Thrown.

bool DenseTnlp::eval_f(Index /*n*/, const Number* x, bool /*new_x*/, Number& obj_value) {
  obj_value = view_->Objective(x);
  return true;
}

bool DenseTnlp::eval_grad_f(Index /*n*/, const Number* x, bool /*new_x*/, Number* grad_f) {
  view_->Gradient(x, grad_f);
  return true;
}

bool DenseTnlp::eval_g(Index /*n*/, const Number* x, bool /*new_x*/, Index /*m*/, Number* g) {
  view_->Constraints(x, g);
  return true;
}

bool DenseTnlp::eval_jac_g(Index n, const Number* x, bool /*new_x*/, Index m, Index /*nele*/,
                           Index* iRow, Index* jCol, Number* values) {
  if (values == nullptr) {
    // Dense, row-major: entry k = i * n + j, the host's own layout.
    Index k = 0;
    for (Index i = 0; i < m; ++i) {
      for (Index j = 0; j < n; ++j, ++k) {
        iRow[k] = i;
        jCol[k] = j;
      }
    }
    return true;
  }
  view_->Jacobian(x, values);
  return true;
}

bool DenseTnlp::eval_h(Index n, const Number* x, bool /*new_x*/, Number obj_factor,
                       Index /*m*/, const Number* lambda, bool /*new_lambda*/, Index /*nele*/,
                       Index* iRow, Index* jCol, Number* values) {
  if (values == nullptr) {
    // Lower triangle, column by column, so that each column is one contiguous run of the
    // host's column-major matrix.
    Index k = 0;
    for (Index j = 0; j < n; ++j) {
      for (Index i = j; i < n; ++i, ++k) {
        iRow[k] = i;
        jCol[k] = j;
      }
    }
    return true;
  }
  view_->LagrangianHessian(x, obj_factor, lambda, hessian_full_.data());
  Number* out = values;
  const size_t un = static_cast<size_t>(n);
  for (size_t j = 0; j < un; ++j) {
    const double* column = hessian_full_.data() + j * un;
    out = std::copy(column + j, column + un, out);
  }
  return true;
}

void DenseTnlp::finalize_solution(Ipopt::SolverReturn status, Index n, const Number* x,
                                  const Number* /*z_L*/, const Number* /*z_U*/, Index m,
                                  const Number* /*g*/, const Number* lambda,
                                  Number /*obj_value*/, const Ipopt::IpoptData* /*ip_data*/,
                                  Ipopt::IpoptCalculatedQuantities* /*ip_cq*/) {
  solver_return_ = status;
  if (x == nullptr) return;
  finalized_ = true;
  std::copy(x, x + n, x_.begin());
  if (m > 0 && lambda != nullptr) std::copy(lambda, lambda + m, lambda_.begin());
}

bool DenseTnlp::intermediate_callback(Ipopt::AlgorithmMode /*mode*/, Index iter,
                                      Number /*obj_value*/, Number /*inf_pr*/,
                                      Number /*inf_du*/, Number /*mu*/, Number /*d_norm*/,
                                      Number /*regularization_size*/, Number /*alpha_du*/,
                                      Number /*alpha_pr*/, Index /*ls_trials*/,
                                      const Ipopt::IpoptData* /*ip_data*/,
                                      Ipopt::IpoptCalculatedQuantities* /*ip_cq*/) {
  iterations_ = iter;
  if (view_->ShouldStop()) {
    stop_reason_ = StopReason::kCancelled;
    return false;
  }
  // max_cpu_time counts the CPU time of the whole process (every host thread) and is checked
  // by Ipopt only in its convergence test; the wall-clock deadline is the host's contract.
  if (has_deadline_ && Clock::now() >= deadline_) {
    stop_reason_ = StopReason::kWallTime;
    return false;
  }
  return true;
}

}  // namespace clothmpc::solver_ipopt
