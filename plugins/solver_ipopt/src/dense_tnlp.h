// The Ipopt TNLP that forwards to the host's dense callbacks of one clothmpc_problem.
#ifndef CLOTHMPC_PLUGINS_SOLVER_IPOPT_DENSE_TNLP_H_
#define CLOTHMPC_PLUGINS_SOLVER_IPOPT_DENSE_TNLP_H_

#include <chrono>
#include <vector>

#include <IpTNLP.hpp>

#include "clothmpc/sdk/problem_view.h"

namespace clothmpc::solver_ipopt {

/// Why the intermediate callback asked Ipopt to stop.
enum class StopReason { kNone, kCancelled, kWallTime };

/// Adapts the dense host callbacks to Ipopt: the Jacobian is declared dense (row-major, exactly
/// the host's layout, so it is written in place) and the Hessian structure is the full lower
/// triangle, copied column by column out of the host's full column-major matrix.
/// One instance lives as long as its solver and is re-bound for every solve; not thread-safe.
class DenseTnlp final : public Ipopt::TNLP {
 public:
  using Clock = std::chrono::steady_clock;

  /// Points the adapter at one solve. `view` must outlive the solve. `use_multipliers`: hand
  /// the host's constraint multipliers to Ipopt when it asks for them (warm_start_init_point).
  /// `time_limit_s` <= 0: no wall-clock limit.
  void Bind(const sdk::ProblemView& view, bool use_multipliers, Clock::time_point start,
            double time_limit_s);

  bool finalized() const { return finalized_; }
  Ipopt::SolverReturn solver_return() const { return solver_return_; }
  /// Primal and constraint multipliers of the final iterate (valid when finalized()).
  const std::vector<double>& x() const { return x_; }
  const std::vector<double>& lambda() const { return lambda_; }
  /// Last iteration number reported to the intermediate callback (0 before the first).
  int iterations() const { return iterations_; }
  StopReason stop_reason() const { return stop_reason_; }

  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac_g,
                    Ipopt::Index& nnz_h_lag, IndexStyleEnum& index_style) override;
  bool get_bounds_info(Ipopt::Index n, Ipopt::Number* x_l, Ipopt::Number* x_u, Ipopt::Index m,
                       Ipopt::Number* g_l, Ipopt::Number* g_u) override;
  bool get_starting_point(Ipopt::Index n, bool init_x, Ipopt::Number* x, bool init_z,
                          Ipopt::Number* z_L, Ipopt::Number* z_U, Ipopt::Index m,
                          bool init_lambda, Ipopt::Number* lambda) override;
  bool eval_f(Ipopt::Index n, const Ipopt::Number* x, bool new_x,
              Ipopt::Number& obj_value) override;
  bool eval_grad_f(Ipopt::Index n, const Ipopt::Number* x, bool new_x,
                   Ipopt::Number* grad_f) override;
  bool eval_g(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Index m,
              Ipopt::Number* g) override;
  bool eval_jac_g(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Index m,
                  Ipopt::Index nele_jac, Ipopt::Index* iRow, Ipopt::Index* jCol,
                  Ipopt::Number* values) override;
  bool eval_h(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Number obj_factor,
              Ipopt::Index m, const Ipopt::Number* lambda, bool new_lambda,
              Ipopt::Index nele_hess, Ipopt::Index* iRow, Ipopt::Index* jCol,
              Ipopt::Number* values) override;
  void finalize_solution(Ipopt::SolverReturn status, Ipopt::Index n, const Ipopt::Number* x,
                         const Ipopt::Number* z_L, const Ipopt::Number* z_U, Ipopt::Index m,
                         const Ipopt::Number* g, const Ipopt::Number* lambda,
                         Ipopt::Number obj_value, const Ipopt::IpoptData* ip_data,
                         Ipopt::IpoptCalculatedQuantities* ip_cq) override;
  bool intermediate_callback(Ipopt::AlgorithmMode mode, Ipopt::Index iter,
                             Ipopt::Number obj_value, Ipopt::Number inf_pr,
                             Ipopt::Number inf_du, Ipopt::Number mu, Ipopt::Number d_norm,
                             Ipopt::Number regularization_size, Ipopt::Number alpha_du,
                             Ipopt::Number alpha_pr, Ipopt::Index ls_trials,
                             const Ipopt::IpoptData* ip_data,
                             Ipopt::IpoptCalculatedQuantities* ip_cq) override;

 private:
  const sdk::ProblemView* view_ = nullptr;
  bool use_multipliers_ = false;
  bool has_deadline_ = false;
  Clock::time_point deadline_{};

  bool finalized_ = false;
  Ipopt::SolverReturn solver_return_ = Ipopt::UNASSIGNED;
  int iterations_ = 0;
  StopReason stop_reason_ = StopReason::kNone;
  std::vector<double> x_;
  std::vector<double> lambda_;
  std::vector<double> hessian_full_;  // n x n column-major, reused across solves
};

}  // namespace clothmpc::solver_ipopt

#endif  // CLOTHMPC_PLUGINS_SOLVER_IPOPT_DENSE_TNLP_H_
