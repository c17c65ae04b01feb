#include "nlopt_solver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <memory>
#include <sstream>
#include <string>

#include <Eigen/Dense>

#include "clothmpc/sdk/problem_view.h"

namespace clothmpc::solver_nlopt {
namespace {

using Clock = std::chrono::steady_clock;

std::string Prefix() { return sdk::TableOf<Options>().plugin_name() + ": "; }

// 17 significant digits, as the SDK words the problem's numbers (ProblemView::Number).
std::string FormatNumber(double v) { return sdk::ProblemView::Number(v); }

// A returned point counts as feasible when no constraint is violated by more than this (or
// by constraint_tol, if that is looser). SLSQP ends a few ulps to ~1e-12 off an equality
// whose value is O(0.1) (the rigid link); 1e-9 leaves room without hiding a real failure.
constexpr double kFeasibilityTol = 1e-9;

// A point NLopt stopped at counts as optimal when, besides being feasible, the gradient of
// the Lagrangian on the free variables is below this fraction of the gradient scale. SLSQP
// ends at <= 2e-5 on the conformance problems; a stall (AUGLAG_EQ + CCSAQ on a QP with
// inequalities, stopped on xtol at twice the optimal cost) is at 1. The check is coarse on
// purpose: AUGLAG's sub-solvers leave variables ~1e-8 off a bound, which then count as free
// and show their bound multiplier as a residual of up to ~1e-2.
constexpr double kStationarityTol = 1e-2;

// Distance (relative to 1 + |value|) within which a bound or an inequality side is active.
constexpr double kActiveTol = 1e-9;

// One NLopt constraint made from host row `index`: sign * (g_index(w) - bound), "== 0" for
// equalities and "<= 0" for inequalities.
struct Row {
  int index;
  double sign;
  double bound;
};

// Evaluates the host callbacks for NLopt, caching g and its Jacobian per point (NLopt asks
// for the equality and the inequality constraints separately at the same point), and turns
// should_stop(), the wall-clock limit and host failures into nlopt_force_stop.
class Evaluator {
 public:
  Evaluator(const sdk::ProblemView& view, nlopt_opt opt, Clock::time_point start,
            double time_limit_s)
      : view_(view), opt_(opt), has_deadline_(time_limit_s > 0.0) {
    if (has_deadline_) {
      deadline_ = start + std::chrono::duration_cast<Clock::duration>(
                              std::chrono::duration<double>(time_limit_s));
    }
    const size_t n = static_cast<size_t>(view.num_vars());
    const size_t m = static_cast<size_t>(view.num_constraints());
    x_.assign(n, std::numeric_limits<double>::quiet_NaN());
    g_.resize(m);
    jacobian_.resize(m * n);
  }

  double Objective(unsigned n, const double* x, double* grad) {
    if (stop_ != StopReason::kNone) return HUGE_VAL;  // NLopt is on its way out
    try {
      ++evaluations_;
      if (view_.ShouldStop()) {
        Stop(StopReason::kCancelled);
        return HUGE_VAL;
      }
      // NLopt's own maxtime is checked too, but not inside the sub-solves of AUGLAG.
      if (has_deadline_ && Clock::now() >= deadline_) {
        Stop(StopReason::kWallTime);
        return HUGE_VAL;
      }
      const double f = view_.Objective(x);
      if (grad != nullptr) view_.Gradient(x, grad);
      return f;
    } catch (...) {
      error_ = std::current_exception();
      Stop(StopReason::kError);
      if (grad != nullptr) std::fill(grad, grad + n, 0.0);
      return HUGE_VAL;
    }
  }

  void Constraints(const std::vector<Row>& rows, double* result, unsigned n, const double* x,
                   double* grad) {
    if (stop_ == StopReason::kNone) {
      try {
        Update(n, x, grad != nullptr);
      } catch (...) {
        error_ = std::current_exception();
        Stop(StopReason::kError);
      }
    }
    if (stop_ == StopReason::kError) {
      std::fill(result, result + rows.size(), 0.0);
      if (grad != nullptr) std::fill(grad, grad + rows.size() * n, 0.0);
      return;
    }
    for (size_t k = 0; k < rows.size(); ++k) {
      const Row& r = rows[k];
      result[k] = r.sign * (g_[r.index] - r.bound);
      if (grad != nullptr) {
        const double* source = jacobian_.data() + static_cast<size_t>(r.index) * n;
        double* target = grad + k * n;
        for (unsigned j = 0; j < n; ++j) target[j] = r.sign * source[j];
      }
    }
  }

  int evaluations() const { return evaluations_; }
  StopReason stop_reason() const { return stop_; }
  void RethrowIfFailed() const {
    if (error_) std::rethrow_exception(error_);
  }

 private:
  void Stop(StopReason reason) {
    stop_ = reason;
    nlopt_force_stop(opt_);  // propagates to AUGLAG's running sub-optimiser
  }

  void Update(unsigned n, const double* x, bool need_jacobian) {
    if (!std::equal(x, x + n, x_.begin())) {
      std::copy(x, x + n, x_.begin());
      have_g_ = have_jacobian_ = false;
    }
    if (!have_g_) {
      view_.Constraints(x, g_.data());
      have_g_ = true;
    }
    if (need_jacobian && !have_jacobian_) {
      view_.Jacobian(x, jacobian_.data());
      have_jacobian_ = true;
    }
  }

  const sdk::ProblemView& view_;
  nlopt_opt opt_;
  bool has_deadline_;
  Clock::time_point deadline_{};
  int evaluations_ = 0;
  StopReason stop_ = StopReason::kNone;
  std::exception_ptr error_;
  std::vector<double> x_, g_, jacobian_;
  bool have_g_ = false, have_jacobian_ = false;
};

struct ConstraintSet {
  Evaluator* evaluator;
  std::vector<Row> rows;
};

double ObjectiveThunk(unsigned n, const double* x, double* grad, void* data) {
  return static_cast<Evaluator*>(data)->Objective(n, x, grad);
}

void ConstraintThunk(unsigned /*m*/, double* result, unsigned n, const double* x, double* grad,
                     void* data) {
  const ConstraintSet& set = *static_cast<const ConstraintSet*>(data);
  set.evaluator->Constraints(set.rows, result, n, x, grad);
}

using OptPtr = std::unique_ptr<nlopt_opt_s, decltype(&nlopt_destroy)>;

// Largest violation of the box and of con_lb <= g(w) <= con_ub at w (absolute); leaves g(w)
// in `g`.
double MaxViolation(const sdk::ProblemView& view, const double* w, std::vector<double>& g) {
  const clothmpc_problem& p = view.raw();
  double worst = 0.0;
  for (int i = 0; i < p.num_vars; ++i) {
    worst = std::max({worst, p.var_lb[i] - w[i], w[i] - p.var_ub[i]});
  }
  g.resize(static_cast<size_t>(p.num_constraints));
  if (p.num_constraints > 0) {
    view.Constraints(w, g.data());
    for (int i = 0; i < p.num_constraints; ++i) {
      worst = std::max({worst, p.con_lb[i] - g[i], g[i] - p.con_ub[i]});
    }
  }
  return worst;
}

// First-order check of a returned point, for the convention of eval_hess_lag
// (L = f + lambda' g).
struct Kkt {
  std::vector<double> lambda;  ///< least-squares multipliers, num_constraints
  double stationarity = 0.0;   ///< max |grad_w L| on the free variables, relative (see below)
};

// Least-squares multipliers: grad f + J' lambda = 0 on the variables strictly inside their
// bounds, with lambda = 0 for inequality rows that are not active. At a KKT point they satisfy
// stationarity exactly; the signs that bound multipliers would impose are not enforced, so
// where the dual is not unique they may differ from Ipopt's (which picks the analytic centre).
// The stationarity error is relative to the larger gradient entry at the start or at w (the
// gradient vanishes at an interior optimum, so w alone gives no scale).
Kkt CheckKkt(const sdk::ProblemView& view, const double* w, const double* start,
             const std::vector<double>& g, double active_tol) {
  const clothmpc_problem& p = view.raw();
  const int n = p.num_vars, m = p.num_constraints;
  Kkt kkt;
  kkt.lambda.assign(static_cast<size_t>(m), 0.0);
  std::vector<int> free_vars, active;
  for (int j = 0; j < n; ++j) {
    const double slack = active_tol * (1.0 + std::abs(w[j]));
    if (w[j] > p.var_lb[j] + slack && w[j] < p.var_ub[j] - slack) free_vars.push_back(j);
  }
  for (int i = 0; i < m; ++i) {
    const double slack = active_tol * (1.0 + std::abs(g[i]));
    if (p.con_lb[i] == p.con_ub[i] || g[i] <= p.con_lb[i] + slack ||
        g[i] >= p.con_ub[i] - slack) {
      active.push_back(i);
    }
  }
  Eigen::VectorXd grad(n), grad_start(n);
  view.Gradient(w, grad.data());
  view.Gradient(start, grad_start.data());
  const double scale = std::max(grad.lpNorm<Eigen::Infinity>(),
                                grad_start.lpNorm<Eigen::Infinity>());
  if (free_vars.empty()) return kkt;
  Eigen::VectorXd residual(free_vars.size());
  for (size_t r = 0; r < free_vars.size(); ++r) residual(r) = grad(free_vars[r]);
  if (!active.empty()) {
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> jacobian(m, n);
    view.Jacobian(w, jacobian.data());
    Eigen::MatrixXd a(free_vars.size(), active.size());
    for (size_t r = 0; r < free_vars.size(); ++r) {
      for (size_t c = 0; c < active.size(); ++c) a(r, c) = jacobian(active[c], free_vars[r]);
    }
    // Minimum-norm solution: when active bounds leave some rows indistinguishable on the free
    // variables (e.g. the last link rows with their steps pinned to the box), only their sum
    // is determined by stationarity, and it is shared out evenly rather than arbitrarily.
    const Eigen::VectorXd lambda = a.completeOrthogonalDecomposition().solve(-residual);
    residual += a * lambda;
    for (size_t c = 0; c < active.size(); ++c) kkt.lambda[active[c]] = lambda(c);
  }
  kkt.stationarity = scale > 0.0 ? residual.lpNorm<Eigen::Infinity>() / scale : 0.0;
  return kkt;
}

}  // namespace

clothmpc_solve_status ToSolveStatus(nlopt_result result, bool feasible, bool first_order_ok,
                                    StopReason stop) {
  // Our own stops first: a sub-optimiser of AUGLAG that is forced out mid-line-search may
  // report NLOPT_FAILURE rather than NLOPT_FORCED_STOP.
  if (stop == StopReason::kWallTime) return CLOTHMPC_SOLVE_TIME_LIMIT;
  if (stop == StopReason::kCancelled) return CLOTHMPC_SOLVE_CANCELLED;
  if (stop == StopReason::kError) return CLOTHMPC_SOLVE_FAILED;
  switch (result) {
    case NLOPT_SUCCESS:
    case NLOPT_STOPVAL_REACHED:
    case NLOPT_FTOL_REACHED:
    case NLOPT_XTOL_REACHED:
      // A tolerance on the steps was met, which certifies neither feasibility nor optimality.
      // A feasible point whose first-order check is only loose (near a hold the gradients
      // are ~1e-9 and the relative check is round-off) is usable: ACCEPTABLE.
      if (!feasible) return CLOTHMPC_SOLVE_NUMERICAL;
      return first_order_ok ? CLOTHMPC_SOLVE_OPTIMAL : CLOTHMPC_SOLVE_ACCEPTABLE;
    case NLOPT_MAXEVAL_REACHED:
      return CLOTHMPC_SOLVE_MAX_ITER;
    case NLOPT_MAXTIME_REACHED:
      return CLOTHMPC_SOLVE_TIME_LIMIT;
    case NLOPT_FORCED_STOP:
      return CLOTHMPC_SOLVE_CANCELLED;
    case NLOPT_ROUNDOFF_LIMITED:
      return CLOTHMPC_SOLVE_NUMERICAL;
    case NLOPT_FAILURE:
    case NLOPT_INVALID_ARGS:
    case NLOPT_OUT_OF_MEMORY:
    default:
      return CLOTHMPC_SOLVE_FAILED;
  }
}

NloptSolver::NloptSolver(const nlohmann::json& config, const sdk::Context& context)
    : settings_(NloptSettings::FromJson(config)),
      algorithm_(FindAlgorithm(settings_.algorithm)),
      local_(FindLocalAlgorithm(settings_.local_algorithm)),
      seed_(context.seed) {}

namespace {

// con_lb == con_ub: an equality; otherwise one inequality per finite side.
void SplitConstraints(const clothmpc_problem& problem, ConstraintSet& equalities, ConstraintSet& inequalities) {
  for (int i = 0; i < problem.num_constraints; ++i) {
    if (problem.con_lb[i] == problem.con_ub[i]) {
      equalities.rows.push_back({i, 1.0, problem.con_lb[i]});
      continue;
    }
    if (std::isfinite(problem.con_ub[i])) inequalities.rows.push_back({i, 1.0, problem.con_ub[i]});
    if (std::isfinite(problem.con_lb[i])) {
      inequalities.rows.push_back({i, -1.0, problem.con_lb[i]});
    }
  }
}

// The chosen algorithm must handle the problem's constraints and bounds: one line otherwise.
void CheckAlgorithmFits(const clothmpc_problem& problem, const NloptSettings& settings, const Algorithm& algorithm,
                        const Algorithm& local, const ConstraintSet& equalities, const ConstraintSet& inequalities) {
  const std::string chosen = "/algorithm = \"" + settings.algorithm + "\"";
  if (!equalities.rows.empty() && !algorithm.equality) {
    throw sdk::Error(Prefix() + chosen + " cannot handle the problem's " +
                     std::to_string(equalities.rows.size()) +
                     " equality constraints (con_lb == con_ub); algorithms that can: " +
                     EqualityAlgorithmNames() + ".");
  }
  if (!inequalities.rows.empty() && !algorithm.inequality) {
    throw sdk::Error(Prefix() + chosen + " cannot handle inequality constraints.");
  }
  if (algorithm.id == NLOPT_AUGLAG_EQ && !inequalities.rows.empty() && !local.inequality) {
    throw sdk::Error(Prefix() + chosen + " hands the problem's " +
                     std::to_string(inequalities.rows.size()) +
                     " inequality constraints to /local_algorithm = \"" +
                     settings.local_algorithm +
                     "\", which cannot handle them; use slsqp, mma, ccsaq or cobyla.");
  }
  if (algorithm.needs_finite_bounds) {
    for (unsigned j = 0; j < static_cast<unsigned>(problem.num_vars); ++j) {
      if (!std::isfinite(problem.var_lb[j]) || !std::isfinite(problem.var_ub[j])) {
        throw sdk::Error(Prefix() + chosen + " needs finite bounds on every variable; variable " +
                         std::to_string(j) + " has [" + FormatNumber(problem.var_lb[j]) + ", " +
                         FormatNumber(problem.var_ub[j]) + "].");
      }
    }
  }
}

// The NLopt problem: bounds, objective, constraints with their tolerance, the stopping rules
// and the local optimiser of the AUGLAG family (returned: it must outlive the solve).
OptPtr Configure(nlopt_opt opt, const clothmpc_problem& problem, const NloptSettings& settings,
                 const Algorithm& algorithm, const Algorithm& local, Evaluator& evaluator, ConstraintSet& equalities,
                 ConstraintSet& inequalities) {
  const unsigned n = static_cast<unsigned>(problem.num_vars);
  const auto check = [&](nlopt_result r, const char* what) {
    if (r < 0) {
      throw sdk::Error(Prefix() + what + " failed: " + nlopt_get_errmsg(opt) + ".");
    }
  };
  auto set_stopping = [&](nlopt_opt o) {
    check(nlopt_set_xtol_rel(o, settings.xtol_rel), "nlopt_set_xtol_rel");
    check(nlopt_set_ftol_rel(o, settings.ftol_rel), "nlopt_set_ftol_rel");
    check(nlopt_set_ftol_abs(o, settings.ftol_abs), "nlopt_set_ftol_abs");
  };
  check(nlopt_set_lower_bounds(opt, problem.var_lb), "nlopt_set_lower_bounds");
  check(nlopt_set_upper_bounds(opt, problem.var_ub), "nlopt_set_upper_bounds");
  check(nlopt_set_min_objective(opt, &ObjectiveThunk, &evaluator), "nlopt_set_min_objective");
  if (!equalities.rows.empty()) {
    const std::vector<double> tol(equalities.rows.size(), settings.constraint_tol);
    check(nlopt_add_equality_mconstraint(opt, static_cast<unsigned>(tol.size()), &ConstraintThunk, &equalities,
                                         tol.data()),
          "nlopt_add_equality_mconstraint");
  }
  if (!inequalities.rows.empty()) {
    const std::vector<double> tol(inequalities.rows.size(), settings.constraint_tol);
    check(nlopt_add_inequality_mconstraint(opt, static_cast<unsigned>(tol.size()), &ConstraintThunk,
                                           &inequalities, tol.data()),
          "nlopt_add_inequality_mconstraint");
  }
  set_stopping(opt);
  check(nlopt_set_maxeval(opt, settings.maxeval), "nlopt_set_maxeval");
  if (problem.time_limit_s > 0.0) check(nlopt_set_maxtime(opt, problem.time_limit_s), "nlopt_set_maxtime");
  OptPtr local_opt(nullptr, &nlopt_destroy);
  if (algorithm.needs_local) {
    local_opt.reset(nlopt_create(local.id, n));
    if (!local_opt) throw sdk::Error(Prefix() + "nlopt_create failed for the local algorithm.");
    set_stopping(local_opt.get());
    check(nlopt_set_local_optimizer(opt, local_opt.get()), "nlopt_set_local_optimizer");
  }
  return local_opt;
}

void WriteNloptSolution(const sdk::ProblemView& view, const clothmpc_problem& problem, const std::vector<double>& x,
                   const Kkt& kkt, clothmpc_solve_status status, int evaluations, double violation,
                   Clock::time_point start, clothmpc_solution& solution) {
  const int m = problem.num_constraints;
  std::copy(x.begin(), x.end(), solution.w);
  if (solution.multipliers != nullptr && m > 0) {
    if (kkt.lambda.empty()) {
      // Nothing was computed: hand back what the host gave.
      if (problem.initial_multipliers != nullptr) {
        std::copy(problem.initial_multipliers, problem.initial_multipliers + m, solution.multipliers);
      } else {
        std::fill(solution.multipliers, solution.multipliers + m, 0.0);
      }
    } else {
      std::copy(kkt.lambda.begin(), kkt.lambda.end(), solution.multipliers);
    }
  }
  solution.status = status;
  solution.iterations = evaluations;
  solution.objective = view.Objective(x.data());
  solution.max_constraint_violation = violation;
  solution.solve_time_s = std::chrono::duration<double>(Clock::now() - start).count();
}

}  // namespace

void NloptSolver::DoSolve(const clothmpc_problem& problem, clothmpc_solution& solution) {
  const Clock::time_point start = Clock::now();
  const sdk::ProblemView view(problem);
  const unsigned n = static_cast<unsigned>(problem.num_vars);
  ConstraintSet equalities{nullptr, {}}, inequalities{nullptr, {}};
  SplitConstraints(problem, equalities, inequalities);
  CheckAlgorithmFits(problem, settings_, *algorithm_, *local_, equalities, inequalities);

  // NLopt refuses a start outside the box (NLOPT_INVALID_ARGS): project the warm start.
  std::vector<double> x(problem.initial_guess, problem.initial_guess + n);
  for (unsigned j = 0; j < n; ++j) x[j] = std::clamp(x[j], problem.var_lb[j], problem.var_ub[j]);
  const std::vector<double> start_point = x;
  Kkt kkt;
  clothmpc_solve_status status = CLOTHMPC_SOLVE_CANCELLED;
  int evaluations = 0;
  std::vector<double> g;
  double violation = 0.0;
  if (!view.ShouldStop()) {
    OptPtr opt(nlopt_create(algorithm_->id, n), &nlopt_destroy);
    if (!opt) throw sdk::Error(Prefix() + "nlopt_create failed for " + settings_.algorithm + ".");
    Evaluator evaluator(view, opt.get(), start, problem.time_limit_s);
    equalities.evaluator = inequalities.evaluator = &evaluator;
    const OptPtr local = Configure(opt.get(), problem, settings_, *algorithm_, *local_, evaluator, equalities,
                                   inequalities);
    // ISRES draws from NLopt's global generator: seed it per solve for reproducible runs.
    if (algorithm_->needs_finite_bounds) nlopt_srand(static_cast<unsigned long>(seed_));

    double f = 0.0;
    const nlopt_result result = nlopt_optimize(opt.get(), x.data(), &f);
    evaluator.RethrowIfFailed();
    if (result == NLOPT_INVALID_ARGS) {
      throw sdk::Error(Prefix() + "NLopt rejected the problem: " + nlopt_get_errmsg(opt.get()) + ".");
    }
    evaluations = evaluator.evaluations();
    // The algorithms keep to the box up to rounding; make it exact.
    for (unsigned j = 0; j < n; ++j) x[j] = std::clamp(x[j], problem.var_lb[j], problem.var_ub[j]);
    violation = MaxViolation(view, x.data(), g);
    // After a stop for time or at the host's request, return at once: no first-order check.
    const bool interrupted = evaluator.stop_reason() != StopReason::kNone ||
                             result == NLOPT_MAXTIME_REACHED || result == NLOPT_FORCED_STOP;
    if (!interrupted) kkt = CheckKkt(view, x.data(), start_point.data(), g, kActiveTol);
    const bool feasible = !interrupted && violation <= std::max(settings_.constraint_tol, kFeasibilityTol);
    const bool first_order_ok = feasible && kkt.stationarity <= kStationarityTol;
    status = ToSolveStatus(result, feasible, first_order_ok, evaluator.stop_reason());
  } else {
    violation = MaxViolation(view, x.data(), g);
  }
  WriteNloptSolution(view, problem, x, kkt, status, evaluations, violation, start, solution);
}

}  // namespace clothmpc::solver_nlopt
