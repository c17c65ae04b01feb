#include "sqp_solver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>
#include <string>

#include "clothmpc/sdk/problem_view.h"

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

std::string Prefix() { return std::string(kPluginName) + ": "; }


double Violation(double lo, double hi, double value) {
  return std::max({0.0, lo - value, value - hi});
}

// Misuse by the host: always checked, values in the message.
void CheckProblem(const sdk::ProblemView& view, const clothmpc_solution& solution) {
  view.CheckUsable(solution, Prefix(), true);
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

bool AllFinite(const std::vector<double>& v, size_t count) {
  for (size_t i = 0; i < count; ++i) {
    if (!std::isfinite(v[i])) return false;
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
  for (int b = 0; b < size; ++b) {
    const double* col = W.data() + static_cast<size_t>(vars[static_cast<size_t>(b)]) * n;
    for (int a = 0; a < size; ++a) block(a, b) = col[vars[static_cast<size_t>(a)]];
  }
}

}  // namespace

double KktResidual::max() const { return std::max({stationarity, feasibility, complementarity}); }

SqpSolver::SqpSolver(const nlohmann::json& config, const sdk::Context& /*context*/)
    : settings_(SqpSettings::FromJson(config)) {}

void SqpSolver::Solve(const clothmpc_problem& problem, clothmpc_solution& solution) {
  const Clock::time_point start = Clock::now();
  const sdk::ProblemView view(problem);
  CheckProblem(view, solution);
  stats_ = SolveStats{};
  const int n = problem.num_vars;
  const int m = problem.num_constraints;
  const size_t nn = static_cast<size_t>(n), mm = static_cast<size_t>(m);
  const double* lb = problem.var_lb;
  const double* ub = problem.var_ub;
  const double* clb = problem.con_lb;
  const double* cub = problem.con_ub;
  const bool exact = settings_.hessian == HessianMode::kExact;
  const bool hessian_constant = (problem.flags & CLOTHMPC_PROBLEM_HESSIAN_CONSTANT) != 0;
  // ∇²L does not depend on λ: the objective mode, or no constraints at all.
  const bool lambda_free = !exact || m == 0;

  Watch watch;
  watch.view = &view;
  watch.start = start;
  watch.limit_s = problem.time_limit_s;

  // The partition the Hessian is factored in.
  const bool grouped = (problem.flags & CLOTHMPC_PROBLEM_GROUP_SEPARABLE) != 0 &&
                       problem.var_group != nullptr && problem.num_groups > 1;
  std::vector<int32_t> groups_key;
  if (grouped) {
    partition_ = Partition::FromGroups(problem.var_group, n, problem.num_groups);
    groups_key.assign(problem.var_group, problem.var_group + n);
  } else {
    partition_ = Partition::Single(n);
    groups_key.assign(nn, 0);
  }
  chol_.Reset(partition_);
  stats_.groups = partition_.num_groups();
  // The hint is checked on the first Hessian of each new grouping, then trusted.
  bool separability_checked = partition_.num_groups() == 1 || groups_key == verified_groups_;

  // Buffers.
  std::vector<double> w(nn), w_trial(nn), w_soc(nn), grad(nn), r(nn);
  std::vector<double> g(mm), g_trial(mm), g_soc(mm), jd(mm), lambda(mm, 0.0), lambda_qp(mm, 0.0);
  std::vector<double> zeros(std::max<size_t>(mm, 1), 0.0), row_inf(mm, 0.0);
  // The dense n x n and m x n buffers are the instance's: no allocation per solve.
  std::vector<double>& jac = jac_;
  std::vector<double>& hess = hess_;
  std::vector<double>& hess_obj = hess_obj_;
  jac.resize(mm * nn);
  hess.resize(nn * nn);
  bool have_hessian = false;
  std::vector<double> bound_lo(nn), bound_hi(nn), row_lo(mm), row_hi(mm);
  bool have_objective_hessian = false;
  MatrixXd block;
  VectorXd correction;

  // The start: the host's guess projected into the box, multipliers from the host, else from
  // the last solve of a problem of this size.
  for (int j = 0; j < n; ++j) w[j] = std::clamp(problem.initial_guess[j], lb[j], ub[j]);
  // Without the warm start every solve depends on the host's data alone.
  const bool memory_fits = settings_.active_set_warm_start && memory_n_ == n && memory_m_ == m;
  if (m > 0 && problem.initial_multipliers != nullptr) {
    for (int i = 0; i < m; ++i) {
      lambda[i] =
          std::isfinite(problem.initial_multipliers[i]) ? problem.initial_multipliers[i] : 0.0;
    }
  } else if (memory_fits) {
    lambda = memory_lambda_;
  }
  std::vector<ActiveItem> warm;
  if (settings_.active_set_warm_start) {
    if (memory_fits) warm = memory_active_;
    // Bounds the guess sits on: the host's shifted guess keeps the last solution's active
    // bounds (shifted with it) exactly at the bound.
    for (int j = 0; j < n; ++j) {
      if (lb[j] == ub[j]) continue;
      if (w[j] == lb[j]) warm.push_back({ActiveItem::kBound, ActiveItem::kLower, j});
      if (w[j] == ub[j]) warm.push_back({ActiveItem::kBound, ActiveItem::kUpper, j});
    }
  }

  double f = 0.0;
  auto evaluate_first_order = [&]() {
    view.Gradient(w.data(), grad.data());
    view.Jacobian(w.data(), jac.data());
    return AllFinite(grad, nn) && AllFinite(jac, mm * nn);
  };
  f = view.Objective(w.data());
  view.Constraints(w.data(), g.data());
  bool finite = std::isfinite(f) && AllFinite(g, mm) && evaluate_first_order();

  // Row ∞-norms of J, J'λ, and the scaled KKT residual at (w, λ).
  double f_scale = 0.0;
  auto kkt_at = [&]() {
    KktResidual k;
    const Eigen::Map<const RowMajor> J(jac.data(), m, n);
    Eigen::Map<VectorXd> rv(r.data(), n);
    rv = Eigen::Map<const VectorXd>(grad.data(), n);
    double jl = 0.0;
    if (m > 0) {
      const VectorXd jtl = J.transpose() * Eigen::Map<const VectorXd>(lambda.data(), m);
      jl = jtl.lpNorm<Eigen::Infinity>();
      rv += jtl;
      for (int i = 0; i < m; ++i) row_inf[i] = J.row(i).lpNorm<Eigen::Infinity>();
    }
    // The gradient's scale: its own size, the constraint forces, and the size of the terms
    // that cancel in it (W w for a quadratic), so that a gradient at the rounding level of
    // those terms counts as zero.
    const Eigen::Map<const VectorXd> wv(w.data(), n);
    const VectorXd hess_w = have_hessian
                                ? VectorXd(Eigen::Map<const MatrixXd>(hess.data(), n, n) * wv)
                                : VectorXd::Zero(n);
    const double hw = hess_w.lpNorm<Eigen::Infinity>();
    // The size of the terms of f(w) = ½w'Hw + g'w + c0 for a quadratic (c0 is bounded by
    // the others and |f|): f's rounding level, below which a decrease cannot be verified.
    f_scale = std::abs(f) + std::abs(wv.dot(hess_w)) +
              std::abs(wv.dot(Eigen::Map<const VectorXd>(grad.data(), n)));
    double g_max = 0.0;
    for (int j = 0; j < n; ++j) g_max = std::max(g_max, std::abs(grad[j]));
    double sigma = std::max({g_max, jl, hw});
    if (!(sigma > 0.0)) sigma = 1.0;
    double stat = 0.0;
    for (int j = 0; j < n; ++j) {
      const double rj = r[j];
      if ((w[j] == lb[j] && rj >= 0.0) || (w[j] == ub[j] && rj <= 0.0)) continue;
      stat = std::max(stat, std::abs(rj));
    }
    k.stationarity = stat / sigma;
    double feas = 0.0, comp = 0.0;
    for (int i = 0; i < m; ++i) {
      const double lo = clb[i], hi = cub[i], gi = g[i];
      if (gi < lo) feas = std::max(feas, (lo - gi) / std::max(1.0, std::abs(lo)));
      if (gi > hi) feas = std::max(feas, (gi - hi) / std::max(1.0, std::abs(hi)));
      if (lo == hi || lambda[i] == 0.0) continue;
      const double weight = std::abs(lambda[i]) * row_inf[i] / sigma;
      // λ > 0 belongs to the upper side, λ < 0 to the lower side (L = f + λ'g).
      const double side = lambda[i] > 0.0 ? hi : lo;
      if (!std::isfinite(side)) {
        comp = std::max(comp, weight);
      } else {
        const double slack = std::max(0.0, lambda[i] > 0.0 ? hi - gi : gi - lo);
        comp = std::max(comp, std::min(weight, slack / std::max(1.0, std::abs(side))));
      }
    }
    k.feasibility = feas;
    k.complementarity = comp;
    return k;
  };
  auto violation_sum = [&](const std::vector<double>& values) {
    double v = 0.0;
    for (int i = 0; i < m; ++i) v += Violation(clb[i], cub[i], values[i]);
    return v;
  };

  // Factors the Hessian in hess (regularised where a block is not positive definite).
  auto factor = [&]() -> bool {
    for (int gi = 0; gi < partition_.num_groups(); ++gi) {
      ExtractBlock(hess, partition_, gi, block);
      if (chol_.FactorGroup(gi, block)) continue;
      ++stats_.hessian_fallbacks;
      if (exact && m > 0) {
        // The constraint curvature made this block indefinite: use the objective's.
        if (!have_objective_hessian || !hessian_constant) {
          hess_obj.resize(nn * nn);
          view.LagrangianHessian(w.data(), 1.0, zeros.data(), hess_obj.data());
          have_objective_hessian = true;
        }
        MatrixXd objective_block;
        ExtractBlock(hess_obj, partition_, gi, objective_block);
        if (chol_.FactorGroup(gi, objective_block)) continue;
      }
      double norm = 0.0;
      for (int a = 0; a < block.rows(); ++a) norm = std::max(norm, block.row(a).lpNorm<1>());
      double delta = 1e-8 * std::max(norm, 1e-300);
      bool done = false;
      for (int k = 0; k < 20 && !done; ++k, delta *= 10.0) {
        MatrixXd shifted = block;
        shifted.diagonal().array() += delta;
        done = chol_.FactorGroup(gi, shifted);
      }
      if (!done) return false;
    }
    return true;
  };

  int32_t status = -1;
  int iterations = 0;
  double nu = 0.0;  // ℓ1 penalty
  bool factor_current = false;
  const double acceptable = std::max(settings_.tol, 0.1 * std::sqrt(settings_.tol));
  std::vector<ActiveItem> last_active;

  if (!finite) status = CLOTHMPC_SOLVE_NUMERICAL;
  while (status < 0) {
    if (watch.Check()) {
      status = watch.reason;
      break;
    }
    // The Hessian at (w, λ): needed for the QP, and its norm scales the KKT test. The first
    // iteration evaluates it before the test; later ones test with the last iteration's norm
    // and evaluate only when a QP follows, so a converged point costs no Hessian.
    auto evaluate_hessian = [&]() -> bool {
      view.LagrangianHessian(w.data(), 1.0, lambda_free || m == 0 ? zeros.data() : lambda.data(),
                             hess.data());
      factor_current = false;
      have_hessian = true;
      // A non-finite entry fails the factorisation (NUMERICAL) rather than being scanned for.
      return true;
    };
    const bool constant_hessian = lambda_free && hessian_constant;
    if (iterations == 0 && !evaluate_hessian()) {
      status = CLOTHMPC_SOLVE_NUMERICAL;
      break;
    }
    stats_.kkt = kkt_at();
    const double kkt = stats_.kkt.max();
    if (kkt <= settings_.tol) {
      status = CLOTHMPC_SOLVE_OPTIMAL;
      break;
    }
    if (iterations >= settings_.max_iter) {
      status = kkt <= acceptable ? CLOTHMPC_SOLVE_ACCEPTABLE : CLOTHMPC_SOLVE_MAX_ITER;
      break;
    }
    if (iterations > 0 && !constant_hessian && !evaluate_hessian()) {
      status = CLOTHMPC_SOLVE_NUMERICAL;
      break;
    }
    if (!separability_checked) {
      separability_checked = true;
      if (BlockDiagonal(hess, partition_)) {
        verified_groups_ = groups_key;
      } else {
        // The host's GROUP_SEPARABLE hint does not hold: factor densely.
        partition_ = Partition::Single(n);
        chol_.Reset(partition_);
        groups_key.assign(nn, 0);
        factor_current = false;
      }
    }
    if (!factor_current) {
      const bool constant = constant_hessian;
      if (constant && !cached_hessian_.empty() && cached_hessian_.size() == hess.size() &&
          cached_groups_ == groups_key &&
          std::memcmp(cached_hessian_.data(), hess.data(), hess.size() * sizeof(double)) == 0) {
        stats_.factor_reused = true;
      } else {
        cached_hessian_.clear();
        if (!factor()) {
          status = CLOTHMPC_SOLVE_NUMERICAL;
          break;
        }
        if (constant) {
          cached_hessian_ = hess;
          cached_groups_ = groups_key;
        }
      }
      factor_current = true;
    }
    stats_.groups = partition_.num_groups();

    // The QP sub-problem, relaxed towards the current constraint values if inconsistent.
    for (int j = 0; j < n; ++j) {
      bound_lo[j] = lb[j] - w[j];
      bound_hi[j] = ub[j] - w[j];
    }
    QpData data;
    data.c = grad.data();
    data.bound_lo = bound_lo.data();
    data.bound_hi = bound_hi.data();
    data.m = m;
    data.J = jac.data();
    data.row_lo = row_lo.data();
    data.row_hi = row_hi.data();
    std::vector<ActiveItem> qp_warm =
        settings_.active_set_warm_start ? warm : std::vector<ActiveItem>();
    data.warm = &qp_warm;
    data.stop = &Watch::Poll;
    data.stop_user = &watch;
    DualActiveSetQp::Status qp_status = DualActiveSetQp::Status::kInfeasible;
    double theta = 1.0;
    for (double relax : kRelaxations) {
      theta = relax;
      for (int i = 0; i < m; ++i) {
        const double lo = clb[i] - g[i], hi = cub[i] - g[i];
        if (clb[i] == cub[i]) {
          row_lo[i] = row_hi[i] = theta * lo;
        } else if (hi < 0.0) {
          row_hi[i] = theta * hi;
          row_lo[i] = std::min(lo, row_hi[i]);
        } else if (lo > 0.0) {
          row_lo[i] = theta * lo;
          row_hi[i] = std::max(hi, row_lo[i]);
        } else {
          row_lo[i] = lo;
          row_hi[i] = hi;
        }
      }
      qp_status = qp_.Solve(chol_, data);
      stats_.qp_changes += qp_.changes();
      if (qp_status != DualActiveSetQp::Status::kInfeasible) break;
    }
    if (qp_status == DualActiveSetQp::Status::kStopped) {
      status = watch.reason;
      break;
    }
    if (qp_status == DualActiveSetQp::Status::kInfeasible) {
      status = CLOTHMPC_SOLVE_INFEASIBLE;
      break;
    }
    if (qp_status == DualActiveSetQp::Status::kIterationLimit) {
      status = CLOTHMPC_SOLVE_NUMERICAL;
      break;
    }
    ++iterations;
    const VectorXd& d = qp_.d();
    qp_.RowMultipliers(lambda_qp.data());
    last_active = qp_.ActiveInequalities();
    warm = last_active;

    double w_max = 0.0;
    for (int j = 0; j < n; ++j) w_max = std::max(w_max, std::abs(w[j]));
    if (d.lpNorm<Eigen::Infinity>() <= 10.0 * kEps * w_max && theta == 1.0) {
      // The QP's step is rounding: w is a KKT point of the problem with the QP's multipliers.
      lambda = lambda_qp;
      stats_.kkt = kkt_at();
      const double kkt_now = stats_.kkt.max();
      status = kkt_now <= settings_.tol ? CLOTHMPC_SOLVE_OPTIMAL
               : kkt_now <= acceptable  ? CLOTHMPC_SOLVE_ACCEPTABLE
                                        : CLOTHMPC_SOLVE_NUMERICAL;
      break;
    }

    // ℓ1 merit φ = f + ν Σ violation, its directional derivative along d, and the penalty
    // (Nocedal & Wright (18.36) with ρ = ½, kept above the multipliers).
    const double v0 = violation_sum(g);
    double v_lin = 0.0;
    if (m > 0) {
      const Eigen::Map<const RowMajor> J(jac.data(), m, n);
      Eigen::Map<VectorXd>(jd.data(), m).noalias() = J * d;
      for (int i = 0; i < m; ++i) v_lin += Violation(clb[i], cub[i], g[i] + jd[i]);
    }
    const double gd = Eigen::Map<const VectorXd>(grad.data(), n).dot(d);
    double lambda_max = 0.0;
    for (int i = 0; i < m; ++i) lambda_max = std::max(lambda_max, std::abs(lambda_qp[i]));
    double nu_needed = 1.05 * lambda_max;
    if (v0 - v_lin > 0.0) {
      nu_needed = std::max(nu_needed, (gd + 0.5 * qp_.Curvature()) / (0.5 * (v0 - v_lin)));
    }
    if (nu < nu_needed) nu = 1.5 * nu_needed;
    const double dphi = gd + nu * (v_lin - v0);
    const double phi0 = f + nu * v0;
    // A predicted decrease at the rounding level of φ cannot be verified: take the full step.
    const bool rounding_level = -dphi <= 1e3 * kEps * (f_scale + nu * v0);

    auto project = [&](double alpha, const VectorXd& step, std::vector<double>& out) {
      for (int j = 0; j < n; ++j) out[j] = std::clamp(w[j] + alpha * step[j], lb[j], ub[j]);
      if (alpha == 1.0) {
        // A bound the QP holds lands exactly on it.
        for (const ActiveItem& item : qp_.active()) {
          if (item.kind != ActiveItem::kBound) continue;
          out[item.index] = item.side == ActiveItem::kUpper ? ub[item.index] : lb[item.index];
        }
      }
    };
    double alpha = 1.0;
    bool accepted = false, used_soc = false;
    double f_new = 0.0;
    for (;;) {
      if (watch.Check()) break;
      project(alpha, d, w_trial);
      const double ft = view.Objective(w_trial.data());
      view.Constraints(w_trial.data(), g_trial.data());
      const bool ok = std::isfinite(ft) && AllFinite(g_trial, mm);
      const double phit = ok ? ft + nu * violation_sum(g_trial) : kInf;
      if (ok && (phit <= phi0 + kArmijo * alpha * dphi || rounding_level)) {
        accepted = true;
        f_new = ft;
        break;
      }
      if (alpha == 1.0 && theta == 1.0 && ok && m > 0) {
        // Second-order correction: pull the active constraints back onto their sides at the
        // trial point with the least-W-norm step through the QP's factors.
        const std::vector<ActiveItem>& active = qp_.active();
        std::vector<double> target(active.size());
        bool has_row = false;
        for (size_t k = 0; k < active.size(); ++k) {
          const ActiveItem& item = active[k];
          const int i = item.index;
          if (item.kind == ActiveItem::kRow) {
            has_row = true;
            target[k] = (item.side == ActiveItem::kUpper ? cub[i] : clb[i]) - g_trial[i];
          } else {
            target[k] = (item.side == ActiveItem::kUpper ? ub[i] : lb[i]) - w_trial[i];
          }
        }
        if (has_row) {
          qp_.Correction(target, correction);
          for (int j = 0; j < n; ++j)
            w_soc[j] = std::clamp(w_trial[j] + correction[j], lb[j], ub[j]);
          for (const ActiveItem& item : active) {
            if (item.kind != ActiveItem::kBound) continue;
            w_soc[item.index] = item.side == ActiveItem::kUpper ? ub[item.index] : lb[item.index];
          }
          const double fs = view.Objective(w_soc.data());
          view.Constraints(w_soc.data(), g_soc.data());
          const bool soc_ok = std::isfinite(fs) && AllFinite(g_soc, mm);
          if (soc_ok && fs + nu * violation_sum(g_soc) <= phi0 + kArmijo * dphi) {
            w_trial.swap(w_soc);
            g_trial.swap(g_soc);
            f_new = fs;
            accepted = true;
            used_soc = true;
            ++stats_.second_order_corrections;
            break;
          }
        }
      }
      alpha *= 0.5;
      ++stats_.backtracks;
      if (alpha < 1e-12) break;
    }
    if (watch.reason >= 0) {
      status = watch.reason;
      break;
    }
    if (!accepted) {
      stats_.kkt = kkt_at();
      status =
          stats_.kkt.max() <= acceptable ? CLOTHMPC_SOLVE_ACCEPTABLE : CLOTHMPC_SOLVE_NUMERICAL;
      break;
    }
    const double step = used_soc ? 1.0 : alpha;
    for (int i = 0; i < m; ++i) lambda[i] += step * (lambda_qp[i] - lambda[i]);
    const bool moved = !std::equal(w.begin(), w.end(), w_trial.begin());
    w.swap(w_trial);
    g.swap(g_trial);
    f = f_new;
    if (!evaluate_first_order()) {
      status = CLOTHMPC_SOLVE_NUMERICAL;
      break;
    }
    if (!moved) {
      // The step is below the resolution of w: nothing further can change.
      stats_.kkt = kkt_at();
      const double kkt_now = stats_.kkt.max();
      status = kkt_now <= settings_.tol ? CLOTHMPC_SOLVE_OPTIMAL
               : kkt_now <= acceptable  ? CLOTHMPC_SOLVE_ACCEPTABLE
                                        : CLOTHMPC_SOLVE_NUMERICAL;
    }
  }
  stats_.iterations = iterations;
  if (status == CLOTHMPC_SOLVE_CANCELLED || status == CLOTHMPC_SOLVE_TIME_LIMIT ||
      status == CLOTHMPC_SOLVE_NUMERICAL) {
    // The KKT numbers describe the returned point as far as they were computed.
    if (finite) stats_.kkt = kkt_at();
  }

  // Remember what a converged solve found; anything else starts the next solve afresh.
  if (status == CLOTHMPC_SOLVE_OPTIMAL || status == CLOTHMPC_SOLVE_ACCEPTABLE) {
    memory_n_ = n;
    memory_m_ = m;
    memory_lambda_ = lambda;
    memory_active_ = last_active;
  } else {
    memory_n_ = memory_m_ = -1;
    memory_lambda_.clear();
    memory_active_.clear();
  }

  std::copy(w.begin(), w.end(), solution.w);
  if (solution.multipliers != nullptr && m > 0) {
    std::copy(lambda.begin(), lambda.end(), solution.multipliers);
  }
  solution.status = status;
  solution.iterations = iterations;
  solution.objective = f;
  double worst = 0.0;
  for (int j = 0; j < n; ++j) worst = std::max(worst, Violation(lb[j], ub[j], w[j]));
  for (int i = 0; i < m; ++i) worst = std::max(worst, Violation(clb[i], cub[i], g[i]));
  solution.max_constraint_violation = worst;
  solution.solve_time_s = std::chrono::duration<double>(Clock::now() - start).count();
}

}  // namespace clothmpc::solver_sqp
