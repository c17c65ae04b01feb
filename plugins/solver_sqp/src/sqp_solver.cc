#include "sqp_solver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>
#include <string>

#include "clothmpc/sdk/problem_view.h"
#include "sqp_entry.h"

namespace clothmpc::solver_sqp {
namespace {

using Clock = std::chrono::steady_clock;
using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kEps = std::numeric_limits<double>::epsilon();
constexpr double kArmijo = 1e-4;
// Relaxations of an inconsistent linearisation (con_lb - g <= J d <= con_ub - g scaled towards
// the current values, Powell's device): tried in this order.
constexpr double kRelaxations[] = {1.0, 0.5, 0.1, 0.01};
// A full step accepted by the merit function that leaves the rows violated by more than this
// (Σ violation, in the rows' units: m² for the rigid link) is corrected once more, when the
// correction lowers the merit further (see SqpRun::MeritStep).
constexpr double kCorrectAcceptedAbove = 0.1;

std::string Prefix() { return sdk::TableOf<Options>().plugin_name() + ": "; }


double Violation(double lo, double hi, double value) {
  return std::max({0.0, lo - value, value - hi});
}

// Misuse by the host: always checked, values in the message.
void CheckProblem(const sdk::ProblemView& view) {
  const clothmpc_problem& p = view.raw();
  const long long n = p.num_vars, m = p.num_constraints;
  if (n > 100000 || m > 10000000 || n * n > 200000000LL || n * m > 200000000LL) {
    throw sdk::Error(Prefix() + "problem of " + std::to_string(n) + " variables and " +
                     std::to_string(m) + " constraints is too large for dense structures.");
  }
  if ((p.flags & CLOTHMPC_PROBLEM_GROUP_SEPARABLE) != 0 && p.var_group != nullptr) {
    if (p.num_groups < 1) {
      throw sdk::Error(Prefix() + "num_groups = " + std::to_string(p.num_groups) +
                       " with var_group set; expected >= 1.");
    }
    for (long long i = 0; i < n; ++i) {
      if (p.var_group[i] < 0 || p.var_group[i] >= p.num_groups) {
        throw sdk::Error(Prefix() + "var_group[" + std::to_string(i) +
                         "] = " + std::to_string(p.var_group[i]) + "; expected an integer in [0, " +
                         std::to_string(p.num_groups) + ").");
      }
    }
  }
}

// Stops a solve at the host's time limit or when should_stop() says so; remembers why.
struct Watch {
  const sdk::ProblemView* view = nullptr;
  Clock::time_point start;
  double limit_s = 0.0;
  int32_t reason = -1;  // clothmpc_solve_status once stopped

  bool Check() {
    if (reason >= 0) return true;
    if (limit_s > 0.0 && std::chrono::duration<double>(Clock::now() - start).count() >= limit_s) {
      reason = CLOTHMPC_SOLVE_TIME_LIMIT;
    } else if (view->ShouldStop()) {
      reason = CLOTHMPC_SOLVE_CANCELLED;
    }
    return reason >= 0;
  }
  static bool Poll(void* self) { return static_cast<Watch*>(self)->Check(); }
};

// Without a branch per entry (the Jacobian has m x n of them, scanned twice per iteration):
// |x| <= DBL_MAX is false exactly for ±inf and NaN.
bool AllFinite(const std::vector<double>& v, size_t count) {
  constexpr double kMax = std::numeric_limits<double>::max();
  const double* x = v.data();
  size_t i = 0;
  for (; i + 64 <= count; i += 64) {
    bool finite = true;
    for (size_t k = i; k < i + 64; ++k) finite &= std::abs(x[k]) <= kMax;
    if (!finite) return false;
  }
  for (; i < count; ++i) {
    if (!(std::abs(x[i]) <= kMax)) return false;
  }
  return true;
}

// True when W has no entry coupling two groups beyond rounding.
bool BlockDiagonal(const std::vector<double>& W, const Partition& part) {
  const int n = part.n();
  double largest = 0.0;
  for (double v : W) largest = std::max(largest, std::abs(v));
  const double allowed = 1e-13 * largest;
  for (int j = 0; j < n; ++j) {
    const int gj = part.group_of(j);
    const double* col = W.data() + static_cast<size_t>(j) * n;
    for (int i = 0; i < n; ++i) {
      if (part.group_of(i) != gj && std::abs(col[i]) > allowed) return false;
    }
  }
  return true;
}

void ExtractBlock(const std::vector<double>& W, const Partition& part, int g, MatrixXd& block) {
  const int n = part.n();
  const std::vector<int>& vars = part.vars(g);
  const int size = part.size(g);
  block.resize(size, size);
  const int* index = vars.data();
  for (int b = 0; b < size; ++b) {
    const double* col = W.data() + static_cast<size_t>(index[b]) * n;
    double* out = block.col(b).data();
    for (int a = 0; a < size; ++a) out[a] = col[index[a]];
  }
}


// What a solve keeps between solves, by reference: the dense buffers (no allocation per solve),
// the partition and factors of the Hessian, the QP, and the caches of a constant Hessian.
struct Workspace {
  std::vector<double>& jac;
  std::vector<double>& hess;
  std::vector<double>& hess_obj;
  Partition& partition;
  BlockCholesky& chol;
  DualActiveSetQp& qp;
  std::vector<double>& cached_hessian;
  std::vector<int32_t>& cached_groups;
  std::vector<int32_t>& verified_groups;
  std::vector<int32_t>& partition_groups;
  RunBuffers& run;
};

// One SQP solve of the condensed MPC problem: the iterate (w, f, g, ∇f, J, λ), the QP step and
// the ℓ1-merit line search, as the steps of an iteration.
class SqpRun {
 public:
  SqpRun(const sdk::ProblemView& view, const SqpSettings& settings, SolveStats& stats, Workspace& ws,
         Clock::time_point start)
      : view_(view), p_(view.raw()), settings_(settings), stats_(stats), ws_(ws), n_(p_.num_vars),
        m_(p_.num_constraints), nn_(static_cast<size_t>(n_)), mm_(static_cast<size_t>(m_)), lb_(p_.var_lb),
        ub_(p_.var_ub), clb_(p_.con_lb), cub_(p_.con_ub), exact_(settings.hessian == HessianMode::kExact),
        hessian_constant_((p_.flags & CLOTHMPC_PROBLEM_HESSIAN_CONSTANT) != 0),
        // ∇²L does not depend on λ: the objective mode, or no constraints at all.
        lambda_free_(!exact_ || m_ == 0), acceptable_(std::max(settings.tol, 0.1 * std::sqrt(settings.tol))) {
    watch_.view = &view;
    watch_.start = start;
    watch_.limit_s = p_.time_limit_s;
    ChoosePartition();
    // The buffers are kept across solves (no allocation per solve); each starts as a fresh
    // one would, zeros and empty.
    w_.assign(nn_, 0.0), w_trial_.assign(nn_, 0.0), w_soc_.assign(nn_, 0.0), grad_.assign(nn_, 0.0);
    r_.assign(nn_, 0.0);
    g_.assign(mm_, 0.0), g_trial_.assign(mm_, 0.0), g_soc_.assign(mm_, 0.0), jd_.assign(mm_, 0.0);
    lambda_.assign(mm_, 0.0), lambda_qp_.assign(mm_, 0.0);
    zeros_.assign(std::max<size_t>(mm_, 1), 0.0), row_inf_.assign(mm_, 0.0);
    ws_.jac.resize(mm_ * nn_);
    ws_.hess.resize(nn_ * nn_);
    bound_lo_.assign(nn_, 0.0), bound_hi_.assign(nn_, 0.0), row_lo_.assign(mm_, 0.0), row_hi_.assign(mm_, 0.0);
    warm_.clear(), last_active_.clear();
  }

  // The start: the host's guess projected into the box, multipliers from the host, else from
  // the last solve of a problem of this size (`memory`, when it fits).
  void Start(const std::vector<double>* memory_lambda, const std::vector<ActiveItem>* memory_active) {
    for (int j = 0; j < n_; ++j) w_[j] = std::clamp(p_.initial_guess[j], lb_[j], ub_[j]);
    if (m_ > 0 && p_.initial_multipliers != nullptr) {
      for (int i = 0; i < m_; ++i) {
        lambda_[i] = std::isfinite(p_.initial_multipliers[i]) ? p_.initial_multipliers[i] : 0.0;
      }
    } else if (memory_lambda != nullptr) {
      lambda_ = *memory_lambda;
    }
    if (settings_.active_set_warm_start) {
      if (memory_active != nullptr) warm_ = *memory_active;
      // Bounds the guess sits on: the host's shifted guess keeps the last solution's active
      // bounds (shifted with it) exactly at the bound.
      for (int j = 0; j < n_; ++j) {
        if (lb_[j] == ub_[j]) continue;
        if (w_[j] == lb_[j]) warm_.push_back({ActiveItem::kBound, ActiveItem::kLower, j});
        if (w_[j] == ub_[j]) warm_.push_back({ActiveItem::kBound, ActiveItem::kUpper, j});
      }
    }
    f_ = view_.Objective(w_.data());
    view_.Constraints(w_.data(), g_.data());
    finite_ = std::isfinite(f_) && AllFinite(g_, mm_) && EvaluateFirstOrder();
  }

  // Iterates until a status; returns it.
  int32_t Run() {
    if (!finite_) status_ = CLOTHMPC_SOLVE_NUMERICAL;
    while (status_ < 0) {
      if (watch_.Check()) {
        status_ = watch_.reason;
        break;
      }
      // The Hessian at (w, λ): needed for the QP, and its norm scales the KKT test. The first
      // iteration evaluates it before the test; later ones test with the last iteration's
      // norm and evaluate only when a QP follows, so a converged point costs no Hessian.
      const bool constant_hessian = lambda_free_ && hessian_constant_;
      if (iterations_ == 0) EvaluateHessian();
      stats_.kkt = KktAt();
      const double kkt = stats_.kkt.max();
      if (kkt <= settings_.tol) {
        status_ = CLOTHMPC_SOLVE_OPTIMAL;
        break;
      }
      if (iterations_ >= settings_.max_iter) {
        status_ = kkt <= acceptable_ ? CLOTHMPC_SOLVE_ACCEPTABLE : CLOTHMPC_SOLVE_MAX_ITER;
        break;
      }
      if (iterations_ > 0 && !constant_hessian) EvaluateHessian();
      if (!FactorHessian(constant_hessian)) {
        status_ = CLOTHMPC_SOLVE_NUMERICAL;
        break;
      }
      stats_.groups = ws_.partition.num_groups();
      double theta = 1.0;
      if (!SolveQp(theta)) break;
      ++iterations_;
      const VectorXd& d = ws_.qp.d();
      ws_.qp.RowMultipliers(lambda_qp_.data());
      last_active_ = ws_.qp.ActiveInequalities();
      warm_ = last_active_;
      if (StepIsRounding(d, theta)) break;
      if (!MeritStep(d, theta)) break;
    }
    stats_.iterations = iterations_;
    if (status_ == CLOTHMPC_SOLVE_CANCELLED || status_ == CLOTHMPC_SOLVE_TIME_LIMIT ||
        status_ == CLOTHMPC_SOLVE_NUMERICAL) {
      // The KKT numbers describe the returned point as far as they were computed.
      if (finite_) stats_.kkt = KktAt();
    }
    return status_;
  }

  const std::vector<double>& lambda() const { return lambda_; }
  const std::vector<ActiveItem>& last_active() const { return last_active_; }

  void WriteSolution(clothmpc_solution& solution, Clock::time_point start) const {
    std::copy(w_.begin(), w_.end(), solution.w);
    if (solution.multipliers != nullptr && m_ > 0) {
      std::copy(lambda_.begin(), lambda_.end(), solution.multipliers);
    }
    solution.status = status_;
    solution.iterations = iterations_;
    solution.objective = f_;
    double worst = 0.0;
    for (int j = 0; j < n_; ++j) worst = std::max(worst, Violation(lb_[j], ub_[j], w_[j]));
    for (int i = 0; i < m_; ++i) worst = std::max(worst, Violation(clb_[i], cub_[i], g_[i]));
    solution.max_constraint_violation = worst;
    solution.solve_time_s = std::chrono::duration<double>(Clock::now() - start).count();
  }

 private:
  // The partition the Hessian is factored in; the host's GROUP_SEPARABLE hint is checked on
  // the first Hessian of each new grouping, then trusted.
  void ChoosePartition() {
    const bool grouped = (p_.flags & CLOTHMPC_PROBLEM_GROUP_SEPARABLE) != 0 && p_.var_group != nullptr &&
                         p_.num_groups > 1;
    if (grouped) {
      groups_key_.assign(p_.var_group, p_.var_group + n_);
      // The partition depends on var_group alone: the last solve's is kept when it is the same.
      if (ws_.partition_groups != groups_key_) {
        ws_.partition = Partition::FromGroups(p_.var_group, n_, p_.num_groups);
        ws_.partition_groups = groups_key_;
      }
    } else {
      ws_.partition = Partition::Single(n_);
      ws_.partition_groups.clear();
      groups_key_.assign(nn_, 0);
    }
    ws_.chol.Reset(ws_.partition);
    stats_.groups = ws_.partition.num_groups();
    separability_checked_ = ws_.partition.num_groups() == 1 || groups_key_ == ws_.verified_groups;
  }

  bool EvaluateFirstOrder() {
    view_.Gradient(w_.data(), grad_.data());
    view_.Jacobian(w_.data(), ws_.jac.data());
    return AllFinite(grad_, nn_) && AllFinite(ws_.jac, mm_ * nn_);
  }

  // A non-finite entry fails the factorisation (NUMERICAL) rather than being scanned for.
  void EvaluateHessian() {
    view_.LagrangianHessian(w_.data(), 1.0, lambda_free_ || m_ == 0 ? zeros_.data() : lambda_.data(),
                            ws_.hess.data());
    factor_current_ = false;
    have_hessian_ = true;
  }

  // Row ∞-norms of J, J'λ, and the scaled KKT residual at (w, λ).
  KktResidual KktAt() {
    KktResidual k;
    const Eigen::Map<const RowMajor> J(ws_.jac.data(), m_, n_);
    Eigen::Map<VectorXd> rv(r_.data(), n_);
    rv = Eigen::Map<const VectorXd>(grad_.data(), n_);
    double jl = 0.0;
    if (m_ > 0) {
      VectorXd& jtl = ws_.run.jtl;
      jtl.noalias() = J.transpose() * Eigen::Map<const VectorXd>(lambda_.data(), m_);
      jl = jtl.lpNorm<Eigen::Infinity>();
      rv += jtl;
      for (int i = 0; i < m_; ++i) row_inf_[i] = J.row(i).lpNorm<Eigen::Infinity>();
    }
    // The gradient's scale: its own size, the constraint forces, and the size of the terms
    // that cancel in it (W w for a quadratic), so that a gradient at the rounding level of
    // those terms counts as zero.
    const Eigen::Map<const VectorXd> wv(w_.data(), n_);
    VectorXd& hess_w = ws_.run.hess_w;
    if (have_hessian_) {
      hess_w.noalias() = Eigen::Map<const MatrixXd>(ws_.hess.data(), n_, n_) * wv;
    } else {
      hess_w.setZero(n_);
    }
    const double hw = hess_w.lpNorm<Eigen::Infinity>();
    // The size of the terms of f(w) = ½w'Hw + g'w + c0 for a quadratic (c0 is bounded by
    // the others and |f|): f's rounding level, below which a decrease cannot be verified.
    f_scale_ = std::abs(f_) + std::abs(wv.dot(hess_w)) +
               std::abs(wv.dot(Eigen::Map<const VectorXd>(grad_.data(), n_)));
    double g_max = 0.0;
    for (int j = 0; j < n_; ++j) g_max = std::max(g_max, std::abs(grad_[j]));
    double sigma = std::max({g_max, jl, hw});
    if (!(sigma > 0.0)) sigma = 1.0;
    double stat = 0.0;
    for (int j = 0; j < n_; ++j) {
      const double rj = r_[j];
      if ((w_[j] == lb_[j] && rj >= 0.0) || (w_[j] == ub_[j] && rj <= 0.0)) continue;
      stat = std::max(stat, std::abs(rj));
    }
    k.stationarity = stat / sigma;
    double feas = 0.0, comp = 0.0;
    for (int i = 0; i < m_; ++i) {
      const double lo = clb_[i], hi = cub_[i], gi = g_[i];
      if (gi < lo) feas = std::max(feas, (lo - gi) / std::max(1.0, std::abs(lo)));
      if (gi > hi) feas = std::max(feas, (gi - hi) / std::max(1.0, std::abs(hi)));
      if (lo == hi || lambda_[i] == 0.0) continue;
      const double weight = std::abs(lambda_[i]) * row_inf_[i] / sigma;
      // λ > 0 belongs to the upper side, λ < 0 to the lower side (L = f + λ'g).
      const double side = lambda_[i] > 0.0 ? hi : lo;
      if (!std::isfinite(side)) {
        comp = std::max(comp, weight);
      } else {
        const double slack = std::max(0.0, lambda_[i] > 0.0 ? hi - gi : gi - lo);
        comp = std::max(comp, std::min(weight, slack / std::max(1.0, std::abs(side))));
      }
    }
    k.feasibility = feas;
    k.complementarity = comp;
    return k;
  }

  double ViolationSum(const std::vector<double>& values) const {
    double v = 0.0;
    for (int i = 0; i < m_; ++i) v += Violation(clb_[i], cub_[i], values[i]);
    return v;
  }

  // Factors the Hessian in hess (regularised where a block is not positive definite).
  bool Factor() {
    for (int gi = 0; gi < ws_.partition.num_groups(); ++gi) {
      ExtractBlock(ws_.hess, ws_.partition, gi, block_);
      if (ws_.chol.FactorGroupInPlace(gi, block_)) continue;
      ExtractBlock(ws_.hess, ws_.partition, gi, block_);  // the factorisation consumed it
      ++stats_.hessian_fallbacks;
      if (exact_ && m_ > 0) {
        // The constraint curvature made this block indefinite: use the objective's.
        if (!have_objective_hessian_ || !hessian_constant_) {
          ws_.hess_obj.resize(nn_ * nn_);
          view_.LagrangianHessian(w_.data(), 1.0, zeros_.data(), ws_.hess_obj.data());
          have_objective_hessian_ = true;
        }
        MatrixXd objective_block;
        ExtractBlock(ws_.hess_obj, ws_.partition, gi, objective_block);
        if (ws_.chol.FactorGroup(gi, objective_block)) continue;
      }
      double norm = 0.0;
      for (int a = 0; a < block_.rows(); ++a) norm = std::max(norm, block_.row(a).lpNorm<1>());
      double delta = 1e-8 * std::max(norm, 1e-300);
      bool done = false;
      for (int k = 0; k < 20 && !done; ++k, delta *= 10.0) {
        MatrixXd shifted = block_;
        shifted.diagonal().array() += delta;
        done = ws_.chol.FactorGroup(gi, shifted);
      }
      if (!done) return false;
    }
    return true;
  }

  // The factor of this iteration's Hessian: checks the separability hint once, reuses a constant
  // Hessian's factor from the last solve. False: it could not be factored (NUMERICAL).
  bool FactorHessian(bool constant_hessian) {
    if (!separability_checked_) {
      separability_checked_ = true;
      if (BlockDiagonal(ws_.hess, ws_.partition)) {
        ws_.verified_groups = groups_key_;
      } else {
        // The host's GROUP_SEPARABLE hint does not hold: factor densely.
        ws_.partition = Partition::Single(n_);
        ws_.partition_groups.clear();
        ws_.chol.Reset(ws_.partition);
        groups_key_.assign(nn_, 0);
        factor_current_ = false;
      }
    }
    if (factor_current_) return true;
    const bool constant = constant_hessian;
    if (constant && !ws_.cached_hessian.empty() && ws_.cached_hessian.size() == ws_.hess.size() &&
        ws_.cached_groups == groups_key_ &&
        std::memcmp(ws_.cached_hessian.data(), ws_.hess.data(), ws_.hess.size() * sizeof(double)) == 0) {
      stats_.factor_reused = true;
    } else {
      ws_.cached_hessian.clear();
      if (!Factor()) return false;
      if (constant) {
        ws_.cached_hessian = ws_.hess;
        ws_.cached_groups = groups_key_;
      }
    }
    factor_current_ = true;
    return true;
  }

  // The QP sub-problem, relaxed towards the current constraint values if inconsistent. False
  // (with the status) when it gives no step.
  bool SolveQp(double& theta) {
    for (int j = 0; j < n_; ++j) {
      bound_lo_[j] = lb_[j] - w_[j];
      bound_hi_[j] = ub_[j] - w_[j];
    }
    QpData data;
    data.c = grad_.data();
    data.bound_lo = bound_lo_.data();
    data.bound_hi = bound_hi_.data();
    data.m = m_;
    data.J = ws_.jac.data();
    data.row_lo = row_lo_.data();
    data.row_hi = row_hi_.data();
    // warm_ stays as it is while the QP runs (it is replaced after the QP).
    data.warm = settings_.active_set_warm_start ? &warm_ : nullptr;
    data.stop = &Watch::Poll;
    data.stop_user = &watch_;
    DualActiveSetQp::Status qp_status = DualActiveSetQp::Status::kInfeasible;
    for (double relax : kRelaxations) {
      theta = relax;
      for (int i = 0; i < m_; ++i) {
        const double lo = clb_[i] - g_[i], hi = cub_[i] - g_[i];
        if (clb_[i] == cub_[i]) {
          row_lo_[i] = row_hi_[i] = theta * lo;
        } else if (hi < 0.0) {
          row_hi_[i] = theta * hi;
          row_lo_[i] = std::min(lo, row_hi_[i]);
        } else if (lo > 0.0) {
          row_lo_[i] = theta * lo;
          row_hi_[i] = std::max(hi, row_lo_[i]);
        } else {
          row_lo_[i] = lo;
          row_hi_[i] = hi;
        }
      }
      qp_status = ws_.qp.Solve(ws_.chol, data);
      stats_.qp_changes += ws_.qp.changes();
      if (qp_status != DualActiveSetQp::Status::kInfeasible) break;
    }
    if (qp_status == DualActiveSetQp::Status::kStopped) {
      status_ = watch_.reason;
      return false;
    }
    if (qp_status == DualActiveSetQp::Status::kInfeasible) {
      status_ = CLOTHMPC_SOLVE_INFEASIBLE;
      return false;
    }
    if (qp_status == DualActiveSetQp::Status::kIterationLimit) {
      status_ = CLOTHMPC_SOLVE_NUMERICAL;
      return false;
    }
    return true;
  }

  // The QP's step is rounding: w is a KKT point of the problem with the QP's multipliers.
  bool StepIsRounding(const VectorXd& d, double theta) {
    double w_max = 0.0;
    for (int j = 0; j < n_; ++j) w_max = std::max(w_max, std::abs(w_[j]));
    if (!(d.lpNorm<Eigen::Infinity>() <= 10.0 * kEps * w_max && theta == 1.0)) return false;
    lambda_ = lambda_qp_;
    StopWithKktStatus();
    return true;
  }

  // Where the iteration cannot go further: the KKT residual at w decides the status (OPTIMAL
  // within tol, ACCEPTABLE within the acceptable level, else NUMERICAL).
  void StopWithKktStatus() {
    stats_.kkt = KktAt();
    const double kkt_now = stats_.kkt.max();
    status_ = kkt_now <= settings_.tol ? CLOTHMPC_SOLVE_OPTIMAL
              : kkt_now <= acceptable_ ? CLOTHMPC_SOLVE_ACCEPTABLE
                                       : CLOTHMPC_SOLVE_NUMERICAL;
  }

  void Project(double alpha, const VectorXd& step, std::vector<double>& out) const {
    for (int j = 0; j < n_; ++j) out[j] = std::clamp(w_[j] + alpha * step[j], lb_[j], ub_[j]);
    if (alpha == 1.0) {
      // A bound the QP holds lands exactly on it.
      for (const ActiveItem& item : ws_.qp.active()) {
        if (item.kind != ActiveItem::kBound) continue;
        out[item.index] = item.side == ActiveItem::kUpper ? ub_[item.index] : lb_[item.index];
      }
    }
  }

  // Second-order correction: pull the active constraints back onto their sides at the trial
  // point with the least-W-norm step through the QP's factors. True when it is accepted.
  bool SecondOrderCorrection(double phi0, double dphi, double& f_new) {
    const std::vector<ActiveItem>& active = ws_.qp.active();
    std::vector<double> target(active.size());
    bool has_row = false;
    for (size_t k = 0; k < active.size(); ++k) {
      const ActiveItem& item = active[k];
      const int i = item.index;
      if (item.kind == ActiveItem::kRow) {
        has_row = true;
        target[k] = (item.side == ActiveItem::kUpper ? cub_[i] : clb_[i]) - g_trial_[i];
      } else {
        target[k] = (item.side == ActiveItem::kUpper ? ub_[i] : lb_[i]) - w_trial_[i];
      }
    }
    if (!has_row) return false;
    ws_.qp.Correction(target, correction_);
    for (int j = 0; j < n_; ++j) w_soc_[j] = std::clamp(w_trial_[j] + correction_[j], lb_[j], ub_[j]);
    for (const ActiveItem& item : active) {
      if (item.kind != ActiveItem::kBound) continue;
      w_soc_[item.index] = item.side == ActiveItem::kUpper ? ub_[item.index] : lb_[item.index];
    }
    const double fs = view_.Objective(w_soc_.data());
    view_.Constraints(w_soc_.data(), g_soc_.data());
    const bool soc_ok = std::isfinite(fs) && AllFinite(g_soc_, mm_);
    if (!(soc_ok && fs + nu_ * ViolationSum(g_soc_) <= phi0 + kArmijo * dphi)) return false;
    w_trial_.swap(w_soc_);
    g_trial_.swap(g_soc_);
    f_new = fs;
    ++stats_.second_order_corrections;
    return true;
  }

  // ℓ1 merit φ = f + ν Σ violation, its directional derivative along d, and the penalty
  // (Nocedal & Wright (18.36) with ρ = ½, kept above the multipliers); a backtracking search
  // along d, then the move to the accepted point. False (with the status) when the solve ends.
  bool MeritStep(const VectorXd& d, double theta) {
    const double v0 = ViolationSum(g_);
    double v_lin = 0.0;
    if (m_ > 0) {
      const Eigen::Map<const RowMajor> J(ws_.jac.data(), m_, n_);
      Eigen::Map<VectorXd>(jd_.data(), m_).noalias() = J * d;
      for (int i = 0; i < m_; ++i) v_lin += Violation(clb_[i], cub_[i], g_[i] + jd_[i]);
    }
    const double gd = Eigen::Map<const VectorXd>(grad_.data(), n_).dot(d);
    double lambda_max = 0.0;
    for (int i = 0; i < m_; ++i) lambda_max = std::max(lambda_max, std::abs(lambda_qp_[i]));
    double nu_needed = 1.05 * lambda_max;
    if (v0 - v_lin > 0.0) {
      nu_needed = std::max(nu_needed, (gd + 0.5 * ws_.qp.Curvature()) / (0.5 * (v0 - v_lin)));
    }
    if (nu_ < nu_needed) nu_ = 1.5 * nu_needed;
    const double dphi = gd + nu_ * (v_lin - v0);
    const double phi0 = f_ + nu_ * v0;
    // A predicted decrease at the rounding level of φ cannot be verified: take the full step.
    const bool rounding_level = -dphi <= 1e3 * kEps * (f_scale_ + nu_ * v0);

    double alpha = 1.0;
    bool accepted = false, used_soc = false;
    double f_new = 0.0;
    for (;;) {
      if (watch_.Check()) break;
      Project(alpha, d, w_trial_);
      const double ft = view_.Objective(w_trial_.data());
      view_.Constraints(w_trial_.data(), g_trial_.data());
      const bool ok = std::isfinite(ft) && AllFinite(g_trial_, mm_);
      const double phit = ok ? ft + nu_ * ViolationSum(g_trial_) : kInf;
      if (ok && (phit <= phi0 + kArmijo * alpha * dphi || rounding_level)) {
        accepted = true;
        f_new = ft;
        // A full step along the linearised link can leave the corners far from the link's
        // length (the violation after it is the step's own curvature term, up to 1 m² at
        // n 7, Hp 50): the correction, cheap on the QP's factors, then often lands much
        // nearer, and the iterations that would restore the link are saved. It is kept when
        // it lowers the merit below the plain step's.
        double f_soc = 0.0;
        if (alpha == 1.0 && theta == 1.0 && m_ > 0 && ViolationSum(g_trial_) > kCorrectAcceptedAbove &&
            SecondOrderCorrection(phit - kArmijo * dphi, dphi, f_soc)) {
          f_new = f_soc;
          used_soc = true;
        }
        break;
      }
      if (alpha == 1.0 && theta == 1.0 && ok && m_ > 0 && SecondOrderCorrection(phi0, dphi, f_new)) {
        accepted = true;
        used_soc = true;
        break;
      }
      alpha *= 0.5;
      ++stats_.backtracks;
      if (alpha < 1e-12) break;
    }
    if (watch_.reason >= 0) {
      status_ = watch_.reason;
      return false;
    }
    if (!accepted) {
      stats_.kkt = KktAt();
      status_ = stats_.kkt.max() <= acceptable_ ? CLOTHMPC_SOLVE_ACCEPTABLE : CLOTHMPC_SOLVE_NUMERICAL;
      return false;
    }
    const double step = used_soc ? 1.0 : alpha;
    for (int i = 0; i < m_; ++i) lambda_[i] += step * (lambda_qp_[i] - lambda_[i]);
    const bool moved = !std::equal(w_.begin(), w_.end(), w_trial_.begin());
    w_.swap(w_trial_);
    g_.swap(g_trial_);
    f_ = f_new;
    if (!EvaluateFirstOrder()) {
      status_ = CLOTHMPC_SOLVE_NUMERICAL;
      return false;
    }
    if (!moved) {
      // The step is below the resolution of w: nothing further can change.
      StopWithKktStatus();
    }
    return true;
  }

  const sdk::ProblemView& view_;
  const clothmpc_problem& p_;
  const SqpSettings& settings_;
  SolveStats& stats_;
  Workspace& ws_;
  Watch watch_;
  const int n_, m_;
  const size_t nn_, mm_;
  const double *lb_, *ub_, *clb_, *cub_;
  const bool exact_, hessian_constant_, lambda_free_;
  const double acceptable_;
  // The solver's RunBuffers under the names of the iteration.
  RunBuffers& b_ = ws_.run;
  std::vector<int32_t>& groups_key_ = b_.groups_key;
  bool separability_checked_ = false;
  std::vector<double>&w_ = b_.w, &w_trial_ = b_.w_trial, &w_soc_ = b_.w_soc, &grad_ = b_.grad, &r_ = b_.r;
  std::vector<double>&g_ = b_.g, &g_trial_ = b_.g_trial, &g_soc_ = b_.g_soc, &jd_ = b_.jd;
  std::vector<double>&lambda_ = b_.lambda, &lambda_qp_ = b_.lambda_qp;
  std::vector<double>&zeros_ = b_.zeros, &row_inf_ = b_.row_inf;
  std::vector<double>&bound_lo_ = b_.bound_lo, &bound_hi_ = b_.bound_hi, &row_lo_ = b_.row_lo, &row_hi_ = b_.row_hi;
  bool have_hessian_ = false, have_objective_hessian_ = false, factor_current_ = false, finite_ = false;
  MatrixXd& block_ = b_.block;
  VectorXd& correction_ = b_.correction;
  std::vector<ActiveItem>&warm_ = b_.warm, &last_active_ = b_.last_active;
  double f_ = 0.0, f_scale_ = 0.0, nu_ = 0.0;  // nu_: the ℓ1 penalty
  int32_t status_ = -1;
  int iterations_ = 0;
};

}  // namespace

double KktResidual::max() const { return std::max({stationarity, feasibility, complementarity}); }

SqpSolver::SqpSolver(const nlohmann::json& config, const sdk::Context& /*context*/)
    : settings_(SqpSettings::FromJson(config)) {}

void SqpSolver::DoSolve(const clothmpc_problem& problem, clothmpc_solution& solution) {
  const Clock::time_point start = Clock::now();
  const sdk::ProblemView view(problem);
  CheckProblem(view);
  stats_ = SolveStats{};
  const int n = problem.num_vars, m = problem.num_constraints;
  Workspace ws{jac_,           hess_,           hess_obj_,          partition_, chol_, qp_,
               cached_hessian_, cached_groups_, verified_groups_, partition_groups_, run_};
  SqpRun run(view, settings_, stats_, ws, start);
  // Without the warm start every solve depends on the host's data alone.
  const bool memory_fits = settings_.active_set_warm_start && memory_n_ == n && memory_m_ == m;
  run.Start(memory_fits ? &memory_lambda_ : nullptr, memory_fits ? &memory_active_ : nullptr);
  const int32_t status = run.Run();
  // Remember what a converged solve found; anything else starts the next solve afresh.
  if (status == CLOTHMPC_SOLVE_OPTIMAL || status == CLOTHMPC_SOLVE_ACCEPTABLE) {
    memory_n_ = n;
    memory_m_ = m;
    memory_lambda_ = run.lambda();
    memory_active_ = run.last_active();
  } else {
    memory_n_ = memory_m_ = -1;
    memory_lambda_.clear();
    memory_active_.clear();
  }
  run.WriteSolution(solution, start);
}

void SqpSolverDeleter::operator()(SqpSolver* solver) const { delete solver; }

SqpSolverPtr MakeSqpSolver(const nlohmann::json& config, const sdk::Context& context) {
  return SqpSolverPtr(new SqpSolver(config, context));
}

void RunSqpSolver(SqpSolver& solver, const clothmpc_problem& problem, clothmpc_solution& solution) {
  solver.DoSolve(problem, solution);
}

const SolveStats& SqpStats(const SqpSolver& solver) { return solver.last_stats(); }

}  // namespace clothmpc::solver_sqp
