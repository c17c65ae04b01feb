// Tests of solver/sqp on the MPC problems of the paper's closed loop (mpc::CornerProblem built
// from the linear COM of configs/sim_lin.json, on requests recorded from that loop), against
// two references that share no code with it: Ipopt (the authors' solver, through its plug-in)
// and a dense Newton-KKT active-set method written here. Also its stops and its C ABI (its
// settings and its QP alone: plugins/solver_sqp/tests). Nothing here measures time.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <iomanip>
#include <limits>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "test_models.h"
#include "clothmpc/loader/components.h"
#include "clothmpc/loader/registry.h"
#include "clothmpc/mpc/controller.h"
#include "clothmpc/runner/closed_loop.h"
#include "clothmpc/runner/experiment.h"
#include "sqp_entry.h"

namespace clothmpc::solver_sqp {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
constexpr double kInf = std::numeric_limits<double>::infinity();

// ---------------------------------------------------------------------------------------------
// The closed loop of configs/sim_lin.json (traj 6, n 4, Ts 20 ms, Hp 25, rigid link), run once
// per test process with solver/sqp (1 s; Ipopt takes 6 s, and ctest runs every test in its own
// process). Its requests are the states the tests solve from; every check below is on the
// problem itself, against references, so the states need only be the loop's.
// ---------------------------------------------------------------------------------------------

struct Loop {
  std::unique_ptr<runner::Experiment> ex;
  mpc::LinearModel com;
  std::vector<mpc::PlanRequest> requests;
  runner::RunResult result;
};

const Loop& DefaultLoop() {
  static const std::unique_ptr<Loop> loop = [] {
    auto l = std::make_unique<Loop>();
    l->ex = runner::Build(runner::LoadAndValidate(
        fs::path(CLOTHMPC_SOURCE_DIR) / "configs" / "sim_lin.json", {"/solver/plugin=solver/sqp"}));
    runner::RunOptions options;
    options.record_requests = &l->requests;
    l->result = runner::RunClosedLoop(*l->ex, options);
    const loader::ModelComponent::Linear lin = l->ex->com->GetLinear();
    l->com.A = lin.A;
    l->com.B = lin.B;
    l->com.C = lin.C;
    l->com.f = lin.f;
    l->com.ts_s = lin.ts_s > 0 ? lin.ts_s : l->ex->ts_s;
    l->com.n_rows = l->ex->com->n_rows();
    l->com.n_cols = l->ex->com->n_cols();
    return l;
  }();
  return *loop;
}

// Requests every `stride` steps of the loop, starting at `first`.
std::vector<int> Sample(int first, int stride) {
  std::vector<int> steps;
  for (int k = first; k < static_cast<int>(DefaultLoop().requests.size()); k += stride)
    steps.push_back(k);
  return steps;
}

mpc::ProblemOptions Options(int hp = 25, bool link = true) {
  mpc::ProblemOptions o = DefaultLoop().ex->problem_options;
  o.horizon_steps = hp;
  o.link = link ? mpc::Link::kEquality : mpc::Link::kOff;
  return o;
}

// One MPC problem: the controller (which owns the CornerProblem and the buffers of the view),
// prepared for recorded request `step` with the authors' initial guess.
struct Mpc {
  std::unique_ptr<mpc::Controller> controller;
  clothmpc_problem view{};
  // The corner parametrisation (the default) is a CornerProblem.
  const mpc::CornerProblem& problem() const {
    return dynamic_cast<const mpc::CornerProblem&>(controller->problem());
  }
};

std::unique_ptr<Mpc> Prepare(const mpc::ProblemOptions& options, int step, double time_limit_s = 0,
                             int32_t (*should_stop)(void*) = nullptr, void* user = nullptr) {
  const Loop& loop = DefaultLoop();
  auto p = std::make_unique<Mpc>();
  p->controller = std::make_unique<mpc::Controller>(loop.com, options, mpc::WarmStart::kReference);
  mpc::PlanRequest req = loop.requests.at(static_cast<size_t>(step));
  req.window_W =
      reference::Window(loop.ex->trajectory, req.step + loop.ex->lead, options.horizon_steps + 1);
  p->view = p->controller->Prepare(req, time_limit_s, should_stop, user);
  return p;
}

struct Result {
  clothmpc_solution solution{};
  Eigen::VectorXd w, lambda;
};

Result SolveWith(sdk::Solver& solver, const clothmpc_problem& view) {
  Result r;
  r.w = Eigen::VectorXd::Constant(view.num_vars, std::nan(""));
  r.lambda = Eigen::VectorXd::Zero(std::max(1, view.num_constraints));
  r.solution.struct_size = sizeof(clothmpc_solution);
  r.solution.w = r.w.data();
  r.solution.multipliers = view.num_constraints > 0 ? r.lambda.data() : nullptr;
  solver.Solve(view, r.solution);
  r.lambda.conservativeResize(view.num_constraints);
  return r;
}

// Through the handle the plug-in exports (sqp_entry.h): this file shares Eigen objects with the
// host, which is compiled for the x86-64 baseline, and the solver's kernels may not be.
std::unique_ptr<SqpSolverHandle> MakeSqp(const json& extra = json::object()) {
  json entry = {{"plugin", "solver/sqp"}};
  entry.update(extra);
  return std::make_unique<SqpSolverHandle>(entry, sdk::Context{});
}

// Ipopt through its plug-in with the objective scaled by 1e6 (tests/conformance: ipopt_scaled),
// so that its absolute stopping rules bite on the MPC's tiny costs, and without its default
// relaxation of every bound by 1e-8 (bound_relax_factor), which lowers the cost of a problem
// with many active rows measurably (~1e-5 relative with the state bounds).
constexpr double kIpoptScaling = 1e6;
constexpr double kIpoptTol = 1e-8;

Result RunIpopt(const clothmpc_problem& view) {
  static const std::shared_ptr<const loader::Plugin> plugin =
      loader::LoadPluginFile(CLOTHMPC_SOLVER_IPOPT_PATH);
  loader::SolverComponent ipopt(
      plugin,
      {{"plugin", "solver/ipopt"},
       {"tol", kIpoptTol},
       {"options", {{"obj_scaling_factor", kIpoptScaling}, {"bound_relax_factor", 0.0}}}},
      {{"role", "solver"}});
  Result r;
  r.w = Eigen::VectorXd::Zero(view.num_vars);
  r.lambda = Eigen::VectorXd::Zero(std::max(1, view.num_constraints));
  r.solution.struct_size = sizeof(clothmpc_solution);
  r.solution.w = r.w.data();
  r.solution.multipliers = view.num_constraints > 0 ? r.lambda.data() : nullptr;
  ipopt.Solve(view, r.solution);
  return r;
}

// The cost Ipopt stays above the optimum by: its last barrier problem is centred with
// mu = tol / (barrier_tol_factor + 1) = tol / 11 in the scaled objective, so each finite side
// of the box or of an inequality row keeps s z ~ mu (tests/conformance: CostAllowance).
double IpoptAllowance(const clothmpc_problem& v) {
  int sides = 0;
  for (int j = 0; j < v.num_vars; ++j)
    sides += std::isfinite(v.var_lb[j]) + std::isfinite(v.var_ub[j]);
  for (int i = 0; i < v.num_constraints; ++i) {
    if (v.con_lb[i] != v.con_ub[i])
      sides += std::isfinite(v.con_lb[i]) + std::isfinite(v.con_ub[i]);
  }
  return sides * kIpoptTol / 11.0 / kIpoptScaling;
}

// ---------------------------------------------------------------------------------------------
// The independent dense reference: Newton's method on the full KKT system of the problem with
// an active set held as equalities (one dense LU of [W J_A' E_B'; J_A 0 0; E_B 0 0] per step),
// inside a primal-dual active-set loop that adds the most violated bound or row and removes
// the multiplier of the wrong sign, one at a time. No merit function, no Schur complement, no
// grouping, its own evaluation through CornerProblem's C++ methods.
// ---------------------------------------------------------------------------------------------

struct Reference {
  Eigen::VectorXd w, lambda, z;
  double cost = 0.0;
  bool converged = false;
};

Reference DenseReference(const mpc::CornerProblem& P, const clothmpc_problem& v) {
  const int n = v.num_vars, m = v.num_constraints;
  Reference ref;
  Eigen::VectorXd& w = ref.w;
  w.resize(n);
  for (int j = 0; j < n; ++j) w[j] = std::clamp(v.initial_guess[j], v.var_lb[j], v.var_ub[j]);
  Eigen::VectorXd lambda = Eigen::VectorXd::Zero(m), z = Eigen::VectorXd::Zero(n);
  // 0 inactive, -1 lower, +1 upper, 2 equality.
  std::vector<int> bound_side(n, 0), row_side(m, 0);
  for (int i = 0; i < m; ++i) {
    if (v.con_lb[i] == v.con_ub[i]) row_side[i] = 2;
  }
  auto row_target = [&](int i) { return row_side[i] == 1 ? v.con_ub[i] : v.con_lb[i]; };
  for (int outer = 0; outer < 600; ++outer) {
    for (int it = 0; it < 60; ++it) {
      std::vector<int> rows, bounds;
      for (int i = 0; i < m; ++i) {
        if (row_side[i] != 0) rows.push_back(i);
      }
      for (int j = 0; j < n; ++j) {
        if (bound_side[j] != 0) bounds.push_back(j);
      }
      const Eigen::VectorXd grad = P.Gradient(w);
      const Eigen::VectorXd g = P.Constraints(w);
      const Eigen::MatrixXd J = P.Jacobian(w);
      const Eigen::MatrixXd W = P.LagrangianHessian(w, 1.0, lambda);
      const int na = static_cast<int>(rows.size()), nb = static_cast<int>(bounds.size());
      Eigen::MatrixXd K = Eigen::MatrixXd::Zero(n + na + nb, n + na + nb);
      Eigen::VectorXd rhs(n + na + nb);
      K.topLeftCorner(n, n) = W;
      rhs.head(n) = -(grad + J.transpose() * lambda + z);
      for (int a = 0; a < na; ++a) {
        K.block(n + a, 0, 1, n) = J.row(rows[a]);
        K.block(0, n + a, n, 1) = J.row(rows[a]).transpose();
        rhs[n + a] = -(g[rows[a]] - row_target(rows[a]));
      }
      for (int b = 0; b < nb; ++b) {
        const int j = bounds[b];
        K(n + na + b, j) = K(j, n + na + b) = 1.0;
        rhs[n + na + b] = -(w[j] - (bound_side[j] > 0 ? v.var_ub[j] : v.var_lb[j]));
      }
      const Eigen::VectorXd step = K.fullPivLu().solve(rhs);
      w += step.head(n);
      for (int a = 0; a < na; ++a) lambda[rows[a]] += step[n + a];
      for (int b = 0; b < nb; ++b) {
        const int j = bounds[b];
        z[j] += step[n + na + b];
        w[j] = bound_side[j] > 0 ? v.var_ub[j] : v.var_lb[j];
      }
      if (it >= 1 && step.head(n).lpNorm<Eigen::Infinity>() <= 1e-15) break;
    }
    // Most violated inactive bound or inequality row, else a multiplier of the wrong sign.
    const Eigen::VectorXd grad = P.Gradient(w);
    const Eigen::VectorXd g = P.Constraints(w);
    const double scale = std::max(1e-300, grad.lpNorm<Eigen::Infinity>());
    double worst = 1e-13;
    int kind = 0, index = -1, side = 0;
    for (int j = 0; j < n; ++j) {
      if (bound_side[j] != 0) continue;
      if (v.var_lb[j] - w[j] > worst) {
        worst = v.var_lb[j] - w[j];
        kind = 1;
        index = j;
        side = -1;
      }
      if (w[j] - v.var_ub[j] > worst) {
        worst = w[j] - v.var_ub[j];
        kind = 1;
        index = j;
        side = 1;
      }
    }
    for (int i = 0; i < m; ++i) {
      if (row_side[i] != 0) continue;
      if (v.con_lb[i] - g[i] > worst) {
        worst = v.con_lb[i] - g[i];
        kind = 2;
        index = i;
        side = -1;
      }
      if (g[i] - v.con_ub[i] > worst) {
        worst = g[i] - v.con_ub[i];
        kind = 2;
        index = i;
        side = 1;
      }
    }
    if (kind == 1) {
      bound_side[index] = side;
      continue;
    }
    if (kind == 2) {
      row_side[index] = side;
      continue;
    }
    // L = f + λ'g + z'w: an upper side needs a multiplier >= 0, a lower side <= 0.
    double wrong = 1e-12 * scale;
    for (int j = 0; j < n; ++j) {
      if (bound_side[j] * z[j] < -wrong) {
        wrong = -bound_side[j] * z[j];
        kind = 1;
        index = j;
      }
    }
    for (int i = 0; i < m; ++i) {
      if (row_side[i] == 2) continue;
      if (row_side[i] * lambda[i] < -wrong) {
        wrong = -row_side[i] * lambda[i];
        kind = 2;
        index = i;
      }
    }
    if (kind == 1) {
      bound_side[index] = 0;
      z[index] = 0.0;
      continue;
    }
    if (kind == 2) {
      row_side[index] = 0;
      lambda[index] = 0.0;
      continue;
    }
    ref.converged = true;
    break;
  }
  ref.lambda = lambda;
  ref.z = z;
  ref.cost = P.Objective(w);
  return ref;
}

// ---------------------------------------------------------------------------------------------
// The checks every MPC solution gets.
// ---------------------------------------------------------------------------------------------

// KKT of the problem at the solver's (w, λ), computed from CornerProblem's C++ methods: the
// box exactly, the rigid link to 1e-9 m², every other row to 1e-9, stationarity with the
// bound multipliers' signs, and the reported numbers.
void ExpectKkt(const Mpc& mpc, const Result& r, int* active_bounds = nullptr) {
  const mpc::CornerProblem& P = mpc.problem();
  const clothmpc_problem& v = mpc.view;
  const int n = v.num_vars, m = v.num_constraints;
  ASSERT_EQ(r.solution.status, CLOTHMPC_SOLVE_OPTIMAL);
  // The box is the robot's per-step displacement limit: exactly, no tolerance.
  int at_bound = 0;
  for (int j = 0; j < n; ++j) {
    ASSERT_GE(r.w[j], v.var_lb[j]) << "w[" << j << "]";
    ASSERT_LE(r.w[j], v.var_ub[j]) << "w[" << j << "]";
    at_bound += r.w[j] == v.var_lb[j] || r.w[j] == v.var_ub[j];
  }
  if (active_bounds != nullptr) *active_bounds = at_bound;
  const Eigen::VectorXd g = P.Constraints(r.w);
  const int links = mpc.problem().options().link == mpc::Link::kEquality
                        ? mpc.problem().options().horizon_steps
                        : 0;
  for (int i = 0; i < m; ++i) {
    // 1e-9 m² on ||d||² - L² (L² = 0.09 m²): a width error below 2 nm. The solver's own
    // tolerance is 1e-10 on the same residual.
    ASSERT_GE(g[i], v.con_lb[i] - 1e-9) << (i < links ? "link " : "row ") << i;
    ASSERT_LE(g[i], v.con_ub[i] + 1e-9) << (i < links ? "link " : "row ") << i;
  }
  // Stationarity ∇f + J'λ + z = 0 with z = 0 off the bounds, z <= 0 at a lower bound and
  // z >= 0 at an upper one, relative to the gradient's scale (its size, the constraint force
  // and the size of H w, the terms that cancel in it): 1e-9, ten times the solver's tol.
  const Eigen::VectorXd grad = P.Gradient(r.w);
  const Eigen::VectorXd force = P.Jacobian(r.w).transpose() * r.lambda;
  const Eigen::VectorXd residual = grad + force;
  const double sigma = std::max({grad.lpNorm<Eigen::Infinity>(), force.lpNorm<Eigen::Infinity>(),
                                 (P.hessian() * r.w).lpNorm<Eigen::Infinity>()});
  for (int j = 0; j < n; ++j) {
    const double rj = residual[j] / sigma;
    if (r.w[j] == v.var_lb[j]) {
      EXPECT_GE(rj, -1e-9) << "bound multiplier of the wrong sign at w[" << j << "] = lb";
    } else if (r.w[j] == v.var_ub[j]) {
      EXPECT_LE(rj, 1e-9) << "bound multiplier of the wrong sign at w[" << j << "] = ub";
    } else {
      EXPECT_LE(std::abs(rj), 1e-9) << "stationarity at w[" << j << "]";
    }
  }
  // Inequality rows: a multiplier only on an active side, of that side's sign.
  for (int i = 0; i < m; ++i) {
    if (v.con_lb[i] == v.con_ub[i] || r.lambda[i] == 0.0) continue;
    const double weight =
        std::abs(r.lambda[i]) * P.Jacobian(r.w).row(i).lpNorm<Eigen::Infinity>() / sigma;
    if (weight <= 1e-9) continue;
    if (r.lambda[i] > 0) {
      EXPECT_NEAR(g[i], v.con_ub[i], 1e-9) << "row " << i << " has λ > 0 off its upper side";
    } else {
      EXPECT_NEAR(g[i], v.con_lb[i], 1e-9) << "row " << i << " has λ < 0 off its lower side";
    }
  }
  // The reported numbers describe the returned point.
  EXPECT_DOUBLE_EQ(r.solution.objective, P.Objective(r.w));
  EXPECT_NEAR(r.solution.max_constraint_violation, P.MaxViolation(r.w), 1e-15);
  EXPECT_GE(r.solution.iterations, 0);
  EXPECT_GE(r.solution.solve_time_s, 0.0);
}

// Two costs of one problem agree to `relative`, or to the rounding level of the cost's terms:
// near perfect tracking f = ½w'Hw + g'w + c0 cancels to ~1e-13 from terms of ~1e-3, so its
// last digits are rounding (64 ulps of the largest term).
void ExpectSameCost(const mpc::CornerProblem& P, const Eigen::VectorXd& w, double a, double b,
                    double relative, const char* what, double allowance = 0.0) {
  const double terms = std::abs(P.Objective(Eigen::VectorXd::Zero(w.size()))) +
                       std::abs(P.linear_term().dot(w)) + 0.5 * std::abs(w.dot(P.hessian() * w));
  const double noise = 64 * std::numeric_limits<double>::epsilon() * terms;
  EXPECT_LE(std::abs(a - b), relative * std::max(std::abs(a), std::abs(b)) + noise + allowance)
      << std::setprecision(17) << "cost " << a << " vs " << what << " " << b;
}

bool Converged(const Result& r) {
  return r.solution.status == CLOTHMPC_SOLVE_OPTIMAL ||
         r.solution.status == CLOTHMPC_SOLVE_ACCEPTABLE;
}

// ---------------------------------------------------------------------------------------------
// The paper's problem: Hp 25, rigid link, ubound 0.05 m.
// ---------------------------------------------------------------------------------------------

TEST(SqpInTheClosedLoop, ReproducesTheAuthorsKpi) {
  const runner::Kpis& k = DefaultLoop().result.kpis;
  EXPECT_EQ(k.solver_failures, 0);
  EXPECT_EQ(k.fallback_steps, 0);
  EXPECT_EQ(k.solves, k.steps);
  // docs/method.md §8: the authors' setting (Δu, R/Q = 0.2, Hp 25) gives KPI1 = 1.1856 mm with
  // Ipopt (solver/ipopt here: 1.185599 mm). Within the printed digits: ±0.05 µm.
  EXPECT_NEAR(k.kpi1_m, 1.1856e-3, 5e-8);
  // The commanded corners keep the cloth width to rounding (the link holds to 1e-10 m²).
  EXPECT_LE(k.max_link_error_m, 1e-9);
}

TEST(SqpOnTheClosedLoop, MeetsTheKktConditionsWithTheLink) {
  auto sqp = MakeSqp();
  for (int step : Sample(0, 20)) {
    SCOPED_TRACE("request " + std::to_string(step));
    const auto mpc = Prepare(Options(), step);
    const Result r = SolveWith(*sqp, mpc->view);
    ExpectKkt(*mpc, r);
    EXPECT_EQ(sqp->last_stats().groups, 3) << "one Cholesky factor per axis";
    // The cloth width along the horizon: the link in metres.
    EXPECT_LE(mpc->problem().MaxLinkError(r.w), 1e-8);
  }
}

TEST(SqpOnTheClosedLoop, AgreesWithIpopt) {
  auto sqp = MakeSqp();
  for (int step : Sample(10, 50)) {
    SCOPED_TRACE("request " + std::to_string(step));
    const auto mpc = Prepare(Options(), step);
    const Result a = SolveWith(*sqp, mpc->view);
    const Result b = RunIpopt(mpc->view);
    ASSERT_EQ(a.solution.status, CLOTHMPC_SOLVE_OPTIMAL);
    // Ipopt may stop at its acceptable level (15 iterations within 1e-6) on the nearly
    // perfect-tracking requests, where the gradient is rounding.
    ASSERT_TRUE(Converged(b)) << "Ipopt status " << b.solution.status;
    // Relative 1e-6: the same local minimum (convex cost, one minimum of the link manifold near
    // the reference) reached by both to their tolerances.
    ExpectSameCost(mpc->problem(), a.w, a.solution.objective, b.solution.objective, 1e-6, "Ipopt",
                   IpoptAllowance(mpc->view));
    EXPECT_LE((a.w - b.w).lpNorm<Eigen::Infinity>(), 1e-6) << "inputs differ by more than 1 µm";
  }
}

TEST(SqpOnTheClosedLoop, AgreesWithTheDenseReference) {
  auto sqp = MakeSqp();
  for (int step : Sample(30, 60)) {
    SCOPED_TRACE("request " + std::to_string(step));
    const auto mpc = Prepare(Options(), step);
    const Result a = SolveWith(*sqp, mpc->view);
    const Reference ref = DenseReference(mpc->problem(), mpc->view);
    ASSERT_TRUE(ref.converged);
    ASSERT_EQ(a.solution.status, CLOTHMPC_SOLVE_OPTIMAL);
    // Both converge quadratically to the same KKT point: relative 1e-9 on the cost, 1e-9 m on
    // the inputs, 1e-6 relative on the link multipliers (they are ~1e-3 of the gradient).
    ExpectSameCost(mpc->problem(), a.w, a.solution.objective, ref.cost, 1e-9, "the reference");
    EXPECT_LE((a.w - ref.w).lpNorm<Eigen::Infinity>(), 1e-9);
    // The link forces J'λ agree relative to the gradient's scale (λ itself is ~0 when the
    // tracking is perfect).
    const mpc::CornerProblem& P = mpc->problem();
    const Eigen::VectorXd grad = P.Gradient(a.w);
    const double sigma =
        std::max(grad.lpNorm<Eigen::Infinity>(), (P.hessian() * a.w).lpNorm<Eigen::Infinity>());
    EXPECT_LE((P.Jacobian(a.w).transpose() * (a.lambda - ref.lambda)).lpNorm<Eigen::Infinity>(),
              1e-8 * sigma);
  }
}

TEST(SqpOnTheClosedLoop, SolvesEveryHorizonOfTheBenchmark) {
  auto sqp = MakeSqp();
  for (int hp : {10, 15, 50}) {
    for (int step : Sample(200, 150)) {
      SCOPED_TRACE("Hp " + std::to_string(hp) + ", request " + std::to_string(step));
      const auto mpc = Prepare(Options(hp), step);
      const Result r = SolveWith(*sqp, mpc->view);
      ExpectKkt(*mpc, r);
      const Reference ref = DenseReference(mpc->problem(), mpc->view);
      ASSERT_TRUE(ref.converged);
      ExpectSameCost(mpc->problem(), r.w, r.solution.objective, ref.cost, 1e-9, "the reference");
    }
  }
}

// The n 10 loop of bench_mpc's rows "n:10-ts10": the LUT's n 7 row of Ts 10 ms written out on a
// 10 x 10 mesh, COM and SOM alike, at Hp 50 (docs/results.md, "An n 10 loop that tracks"). The
// benchmark times its requests as those of a working loop; this holds it to that.
TEST(SqpInTheClosedLoop, TracksTheBenchmarksN10LoopAtHp50) {
  std::vector<std::string> overrides = testing::N10LoopOverrides();
  overrides.push_back("/solver/plugin=solver/sqp");
  auto ex = runner::Build(runner::LoadAndValidate(
      fs::path(CLOTHMPC_SOURCE_DIR) / "configs" / "paper" / "sim_lin_traj6.json", overrides));
  const runner::Kpis k = runner::RunClosedLoop(*ex, runner::RunOptions{}).kpis;
  EXPECT_EQ(k.solver_failures, 0);
  EXPECT_EQ(k.fallback_steps, 0);
  EXPECT_EQ(k.solves, k.steps);
  // 10.16 mm (Ipopt: the same to 0.04 µm), most of it the first 0.1 s while the 10 kg mesh
  // settles; the Ts 20 ms n 10 loop of the other rows ends at 0.47 m.
  EXPECT_LT(k.kpi1_m, 0.012);
  EXPECT_LE(k.max_link_error_m, 1e-9);
}

// ---------------------------------------------------------------------------------------------
// The box active: ubound 0.5 mm per step, about the corners' speed along most of the loop
// (up to 100 of the 150 bounds active).
// ---------------------------------------------------------------------------------------------

mpc::ProblemOptions TightBox() {
  mpc::ProblemOptions options = Options();
  options.max_step_m = 0.0005;
  return options;
}

TEST(SqpWithActiveBox, HoldsTheBoxExactlyAndMatchesBothReferences) {
  auto sqp = MakeSqp();
  int with_active = 0;
  for (int step : Sample(5, 70)) {
    SCOPED_TRACE("request " + std::to_string(step));
    const auto mpc = Prepare(TightBox(), step);
    const Result r = SolveWith(*sqp, mpc->view);
    int active = 0;
    ExpectKkt(*mpc, r, &active);
    with_active += active > 0;
    const Reference ref = DenseReference(mpc->problem(), mpc->view);
    ASSERT_TRUE(ref.converged);
    ExpectSameCost(mpc->problem(), r.w, r.solution.objective, ref.cost, 1e-9, "the reference");
    EXPECT_LE((r.w - ref.w).lpNorm<Eigen::Infinity>(), 1e-9);
    const Result ipopt = RunIpopt(mpc->view);
    ASSERT_TRUE(Converged(ipopt)) << "Ipopt status " << ipopt.solution.status;
    ExpectSameCost(mpc->problem(), r.w, r.solution.objective, ipopt.solution.objective, 1e-6,
                   "Ipopt", IpoptAllowance(mpc->view));
  }
  // The bound must actually bite on a good part of the loop for this test to mean anything.
  EXPECT_GE(with_active, 5);
}

// ---------------------------------------------------------------------------------------------
// State bounds (general inequality rows): a world position bound that cuts 30% of the planned
// excursion of the nodes beyond their first predicted step.
// ---------------------------------------------------------------------------------------------

TEST(SqpWithStateBounds, HonoursActiveStateBoundsAndMatchesIpopt) {
  const int step = 330;
  mpc::ProblemOptions loose = Options();
  loose.state_bounds.enabled = true;
  loose.state_bounds.position_min_W = Eigen::Vector3d::Constant(-2.0);
  loose.state_bounds.position_max_W = Eigen::Vector3d::Constant(2.0);
  auto sqp = MakeSqp();
  const auto free_mpc = Prepare(loose, step);
  const Result free_run = SolveWith(*sqp, free_mpc->view);
  ASSERT_EQ(free_run.solution.status, CLOTHMPC_SOLVE_OPTIMAL);
  // World positions of every node at every predicted step: row value + h, h = lo - con_lb.
  const int links = 25, nodes = DefaultLoop().com.num_nodes();
  const Eigen::VectorXd g = free_mpc->problem().Constraints(free_run.w);
  Eigen::Vector3d first_max = Eigen::Vector3d::Constant(-kInf), all_max = first_max;
  Eigen::Vector3d first_min = Eigen::Vector3d::Constant(kInf), all_min = first_min;
  for (int row = 0; row < free_mpc->view.num_constraints - links; ++row) {
    const int a = row % 3;
    const double p = g[links + row] - free_mpc->view.con_lb[links + row] - 2.0;
    all_max[a] = std::max(all_max[a], p);
    all_min[a] = std::min(all_min[a], p);
    if (row < 3 * nodes) {
      first_max[a] = std::max(first_max[a], p);
      first_min[a] = std::min(first_min[a], p);
    }
  }
  // The side with the largest excursion beyond the first step.
  int axis = 0;
  bool upper = true;
  double excursion = 0.0;
  for (int a = 0; a < 3; ++a) {
    if (all_max[a] - first_max[a] > excursion) {
      excursion = all_max[a] - first_max[a];
      axis = a;
      upper = true;
    }
    if (first_min[a] - all_min[a] > excursion) {
      excursion = first_min[a] - all_min[a];
      axis = a;
      upper = false;
    }
  }
  ASSERT_GT(excursion, 1e-3) << "the plan must move the cloth for the bound to bite";
  mpc::ProblemOptions tight = loose;
  if (upper) {
    tight.state_bounds.position_max_W[axis] = all_max[axis] - 0.3 * excursion;
  } else {
    tight.state_bounds.position_min_W[axis] = all_min[axis] + 0.3 * excursion;
  }
  const auto mpc = Prepare(tight, step);
  const Result r = SolveWith(*sqp, mpc->view);
  ExpectKkt(*mpc, r);
  // Some rows sit on the new bound, with a multiplier of the bound's sign.
  const Eigen::VectorXd gt = mpc->problem().Constraints(r.w);
  int on_bound = 0;
  for (int i = links; i < mpc->view.num_constraints; ++i) {
    const double side = upper ? mpc->view.con_ub[i] : mpc->view.con_lb[i];
    if (std::abs(gt[i] - side) <= 1e-9 && (upper ? r.lambda[i] > 0 : r.lambda[i] < 0)) ++on_bound;
  }
  EXPECT_GE(on_bound, 1);
  EXPECT_GE(r.solution.objective, free_run.solution.objective * (1 - 1e-12));
  // The reference here is Ipopt: with ~1200 nearly parallel rows (neighbouring nodes move
  // alike) the dense active-set reference above cycles, an interior point does not.
  const Result ipopt = RunIpopt(mpc->view);
  ASSERT_TRUE(Converged(ipopt)) << "Ipopt status " << ipopt.solution.status;
  ExpectSameCost(mpc->problem(), r.w, r.solution.objective, ipopt.solution.objective, 1e-6, "Ipopt",
                 IpoptAllowance(mpc->view));
}

// ---------------------------------------------------------------------------------------------
// Without the link the problem is a box QP: one QP, at most one iteration.
// ---------------------------------------------------------------------------------------------

TEST(SqpWithoutTheLink, IsOneQp) {
  auto sqp = MakeSqp();
  for (int step : Sample(15, 70)) {
    SCOPED_TRACE("request " + std::to_string(step));
    const auto mpc = Prepare(Options(25, false), step);
    const Result r = SolveWith(*sqp, mpc->view);
    ExpectKkt(*mpc, r);
    // One QP solves it (none when the authors' guess is already optimal: the cloth at rest).
    EXPECT_LE(r.solution.iterations, 1);
    const Reference ref = DenseReference(mpc->problem(), mpc->view);
    ASSERT_TRUE(ref.converged);
    ExpectSameCost(mpc->problem(), r.w, r.solution.objective, ref.cost, 1e-9, "the reference");
  }
}

// ---------------------------------------------------------------------------------------------
// Warm start: the controller's shifted guess plus the instance's memory give the same answers
// as fresh instances on the authors' guess.
// ---------------------------------------------------------------------------------------------

TEST(SqpWarmStart, ConsecutiveWarmSolvesMatchColdSolves) {
  const Loop& loop = DefaultLoop();
  const mpc::ProblemOptions options = Options();
  mpc::Controller warm_controller(loop.com, options, mpc::WarmStart::kShifted);
  auto warm = MakeSqp();
  int warm_iterations = 0, cold_iterations = 0;
  for (int step = 300; step < 360; ++step) {
    SCOPED_TRACE("request " + std::to_string(step));
    const clothmpc_problem view =
        warm_controller.Prepare(loop.requests[static_cast<size_t>(step)], 0.0);
    const Result a = SolveWith(*warm, view);
    ASSERT_EQ(a.solution.status, CLOTHMPC_SOLVE_OPTIMAL);
    warm_controller.Accept(a.w.data());
    warm_iterations += a.solution.iterations;
    const auto cold_mpc = Prepare(options, step);
    auto cold = MakeSqp();
    const Result b = SolveWith(*cold, cold_mpc->view);
    ASSERT_EQ(b.solution.status, CLOTHMPC_SOLVE_OPTIMAL);
    cold_iterations += b.solution.iterations;
    // Two converged solves of one problem from different starts: relative 1e-9.
    ExpectSameCost(cold_mpc->problem(), b.w, a.solution.objective, b.solution.objective, 1e-9,
                   "cold");
    EXPECT_LE((a.w - b.w).lpNorm<Eigen::Infinity>(), 1e-9);
  }
  EXPECT_LE(warm_iterations, cold_iterations);
}

int BusyRequest() {
  static const int step = [] {
    for (int k = 0; k < static_cast<int>(DefaultLoop().requests.size()); k += 5) {
      const auto mpc = Prepare(TightBox(), k);
      auto sqp = MakeSqp({{"active_set_warm_start", false}});
      SolveWith(*sqp, mpc->view);
      if (sqp->last_stats().qp_changes >= 10) return k;
    }
    return -1;
  }();
  return step;
}

TEST(SqpWarmStart, StartsFromTheLastActiveSetOfATightBox) {
  ASSERT_GE(BusyRequest(), 0) << "no request makes the 0.5 mm box bite";
  const auto mpc = Prepare(TightBox(), BusyRequest());
  auto warm = MakeSqp();
  const Result first = SolveWith(*warm, mpc->view);
  ASSERT_EQ(first.solution.status, CLOTHMPC_SOLVE_OPTIMAL);
  const int cold_changes = warm->last_stats().qp_changes;
  ASSERT_GT(cold_changes, 0) << "the box must be active for this test";
  // The same problem again from the same guess: the remembered active set is already right.
  const Result again = SolveWith(*warm, mpc->view);
  ASSERT_EQ(again.solution.status, CLOTHMPC_SOLVE_OPTIMAL);
  EXPECT_LT(warm->last_stats().qp_changes, cold_changes);
  ExpectSameCost(mpc->problem(), first.w, again.solution.objective, first.solution.objective, 1e-12,
                 "first");
  // Without the warm start each solve repeats the first one exactly.
  auto memoryless = MakeSqp({{"active_set_warm_start", false}});
  const Result m1 = SolveWith(*memoryless, mpc->view);
  const Result m2 = SolveWith(*memoryless, mpc->view);
  EXPECT_EQ(m1.w, m2.w);
  EXPECT_EQ(memoryless->last_stats().qp_changes, cold_changes);
}

// ---------------------------------------------------------------------------------------------
// Structure: per-axis factors and the dense path agree; the objective-Hessian mode.
// ---------------------------------------------------------------------------------------------

TEST(SqpStructure, PerAxisAndDenseFactorisationsAgree) {
  auto sqp = MakeSqp();
  for (int step : {120, 480}) {
    const auto mpc = Prepare(Options(), step);
    const Result grouped = SolveWith(*sqp, mpc->view);
    EXPECT_EQ(sqp->last_stats().groups, 3);
    clothmpc_problem dense = mpc->view;
    dense.flags &= ~CLOTHMPC_PROBLEM_GROUP_SEPARABLE;
    const Result full = SolveWith(*sqp, dense);
    EXPECT_EQ(sqp->last_stats().groups, 1);
    ASSERT_EQ(grouped.solution.status, CLOTHMPC_SOLVE_OPTIMAL);
    ASSERT_EQ(full.solution.status, CLOTHMPC_SOLVE_OPTIMAL);
    // The same QPs in a different factorisation: rounding-level differences only.
    ExpectSameCost(mpc->problem(), grouped.w, grouped.solution.objective, full.solution.objective,
                   1e-12, "dense");
    EXPECT_LE((grouped.w - full.w).lpNorm<Eigen::Infinity>(), 1e-11);
  }
}

TEST(SqpStructure, DetectsAFalseSeparabilityHint) {
  // var_group that splits each axis's pair (L, R) in two: the link Hessian couples them, so
  // the blocks are not the Hessian's; the solver must notice and factor densely.
  const auto mpc = Prepare(Options(), 250);
  std::vector<int32_t> groups(static_cast<size_t>(mpc->view.num_vars));
  for (int j = 0; j < mpc->view.num_vars; ++j) groups[j] = j % 2;
  clothmpc_problem lying = mpc->view;
  lying.var_group = groups.data();
  lying.num_groups = 2;
  auto sqp = MakeSqp();
  const Result r = SolveWith(*sqp, lying);
  EXPECT_EQ(sqp->last_stats().groups, 1);
  ExpectKkt(*mpc, r);
}

TEST(SqpStructure, FallsBackWhereTheLagrangianHessianIsIndefinite) {
  // Host multipliers of -1 weigh the link's curvature 2 Σ λ_i a a' far beyond the cost's
  // (its smallest eigenvalues are ~1e-3): the exact blocks are indefinite at the start, so
  // the first QP factors the objective's blocks instead; the next iterations recover.
  const auto mpc = Prepare(Options(), 420);
  std::vector<double> lambda0(static_cast<size_t>(mpc->view.num_constraints), -1.0);
  clothmpc_problem view = mpc->view;
  view.initial_multipliers = lambda0.data();
  auto sqp = MakeSqp();
  const Result r = SolveWith(*sqp, view);
  EXPECT_GT(sqp->last_stats().hessian_fallbacks, 0);
  ExpectKkt(*mpc, r);
  auto plain = MakeSqp();
  const Result reference = SolveWith(*plain, mpc->view);
  ExpectSameCost(mpc->problem(), r.w, r.solution.objective, reference.solution.objective, 1e-9,
                 "from zero multipliers");
}

TEST(SqpStructure, ObjectiveHessianModeConvergesToTheSamePoint) {
  auto exact = MakeSqp();
  auto objective = MakeSqp({{"hessian", "objective"}});
  bool factored = false;
  for (int step : {100, 300, 350, 500}) {
    const auto mpc = Prepare(Options(), step);
    const Result a = SolveWith(*exact, mpc->view);
    const Result b = SolveWith(*objective, mpc->view);
    ExpectKkt(*mpc, b);
    ExpectSameCost(mpc->problem(), a.w, a.solution.objective, b.solution.objective, 1e-9, "exact");
    // Its constant Hessian is factored once: every later solve that needs it keeps the factor.
    if (b.solution.iterations == 0) continue;
    EXPECT_EQ(objective->last_stats().factor_reused, factored);
    factored = true;
  }
  EXPECT_TRUE(factored);
}

// ---------------------------------------------------------------------------------------------
// Stops: time limit and should_stop() are statuses, never errors.
// ---------------------------------------------------------------------------------------------

struct StopAfter {
  int from = 1;  // should_stop() is true from this call on
  int calls = 0;
  static int32_t Poll(void* self) {
    auto* s = static_cast<StopAfter*>(self);
    return ++s->calls >= s->from ? 1 : 0;
  }
};

TEST(SqpStops, AtTheTimeLimit) {
  const auto mpc = Prepare(Options(), 200, 1e-9);
  auto sqp = MakeSqp();
  const Result r = SolveWith(*sqp, mpc->view);
  EXPECT_EQ(r.solution.status, CLOTHMPC_SOLVE_TIME_LIMIT);
  EXPECT_EQ(r.solution.iterations, 0);
  for (int j = 0; j < mpc->view.num_vars; ++j) {
    ASSERT_TRUE(std::isfinite(r.w[j]));
    ASSERT_GE(r.w[j], mpc->view.var_lb[j]);
    ASSERT_LE(r.w[j], mpc->view.var_ub[j]);
  }
  EXPECT_TRUE(std::isfinite(r.solution.objective));
  EXPECT_DOUBLE_EQ(r.solution.objective, mpc->problem().Objective(r.w));
}

TEST(SqpStops, WhenTheHostAsks) {
  // Many active-set changes: the QP polls at each of them.
  ASSERT_GE(BusyRequest(), 0);
  for (int from : {1, 2, 5}) {
    SCOPED_TRACE("should_stop from call " + std::to_string(from));
    StopAfter stop{from};
    const auto mpc = Prepare(TightBox(), BusyRequest(), 0.0, &StopAfter::Poll, &stop);
    auto sqp = MakeSqp();
    const Result r = SolveWith(*sqp, mpc->view);
    EXPECT_EQ(r.solution.status, CLOTHMPC_SOLVE_CANCELLED);
    EXPECT_EQ(stop.calls, from) << "the solver stops at the first positive answer";
    if (from == 1) {
      EXPECT_EQ(r.solution.iterations, 0);
    }
    for (int j = 0; j < mpc->view.num_vars; ++j) ASSERT_TRUE(std::isfinite(r.w[j]));
  }
}

TEST(SqpStops, AndTheNextSolveIsAFreshOne) {
  ASSERT_GE(BusyRequest(), 0);
  StopAfter stop{3};
  const auto mpc = Prepare(TightBox(), BusyRequest(), 0.0, &StopAfter::Poll, &stop);
  auto sqp = MakeSqp();
  ASSERT_EQ(SolveWith(*sqp, mpc->view).solution.status, CLOTHMPC_SOLVE_CANCELLED);
  stop.from = std::numeric_limits<int>::max();
  const Result again = SolveWith(*sqp, mpc->view);
  auto fresh = MakeSqp();
  const Result reference = SolveWith(*fresh, mpc->view);
  ASSERT_EQ(again.solution.status, CLOTHMPC_SOLVE_OPTIMAL);
  EXPECT_EQ(again.w, reference.w);  // bit for bit: nothing of the cancelled solve was kept
}

// ---------------------------------------------------------------------------------------------
// The C ABI.
// ---------------------------------------------------------------------------------------------

TEST(SqpPlugin, SolvesThroughTheAbiAndReportsMisuse) {
  const std::shared_ptr<const loader::Plugin> plugin =
      loader::LoadPluginFile(CLOTHMPC_SOLVER_SQP_PATH);
  loader::SolverComponent sqp(plugin, {{"plugin", "solver/sqp"}}, {{"role", "solver"}});
  const auto mpc = Prepare(Options(), 333);
  Result r;
  r.w = Eigen::VectorXd::Zero(mpc->view.num_vars);
  r.lambda = Eigen::VectorXd::Zero(mpc->view.num_constraints);
  r.solution.struct_size = sizeof(clothmpc_solution);
  r.solution.w = r.w.data();
  r.solution.multipliers = r.lambda.data();
  sqp.Solve(mpc->view, r.solution);
  ExpectKkt(*mpc, r);
  // A crossed box is the host's mistake: an error naming the values.
  std::vector<double> lb(mpc->view.var_lb, mpc->view.var_lb + mpc->view.num_vars);
  lb[7] = 1.0;
  clothmpc_problem crossed = mpc->view;
  crossed.var_lb = lb.data();
  try {
    sqp.Solve(crossed, r.solution);
    ADD_FAILURE() << "expected an error";
  } catch (const std::exception& e) {
    EXPECT_EQ(std::string(e.what()),
              "solver/sqp: solve: solver/sqp: var_lb[7] = 1 > var_ub[7] = 0.050000000000000003.");
  }
  EXPECT_THROW(
      loader::SolverComponent(plugin, {{"plugin", "solver/sqp"}, {"tol", -1}}, json::object()),
      std::exception);
}

// ---------------------------------------------------------------------------------------------
// The build with the kernels for this processor (CLOTHMPC_SIMD, plugins/solver_sqp/CMakeLists.txt).
// ---------------------------------------------------------------------------------------------

#ifdef CLOTHMPC_SOLVER_SQP_NATIVE_PATH
// Both builds reach the same KKT point of each request: FMA and 4-wide sums change the rounding,
// never the solution beyond the solver's tolerance (the closed loop then amplifies that rounding:
// docs/results.md). The cost and the link are the problem's, so the two are held to the dense
// reference's tolerances against each other.
TEST(SqpNativeBuild, ReachesTheSameSolutionsAsTheConfiguredBuild) {
  const std::shared_ptr<const loader::Plugin> configured =
      loader::LoadPluginFile(CLOTHMPC_SOLVER_SQP_PATH);
  const std::shared_ptr<const loader::Plugin> native =
      loader::LoadPluginFile(CLOTHMPC_SOLVER_SQP_NATIVE_PATH);
  ASSERT_EQ(native->name, "solver/sqp");
  loader::SolverComponent a(configured, {{"plugin", "solver/sqp"}}, {{"role", "solver"}});
  loader::SolverComponent b(native, {{"plugin", "solver/sqp"}}, {{"role", "solver"}});
  int solved = 0;
  for (int step : Sample(0, 7)) {
    SCOPED_TRACE("request " + std::to_string(step));
    const auto mpc = Prepare(Options(), step);
    Result ra, rb;
    for (auto [solver, r] : {std::pair{&a, &ra}, std::pair{&b, &rb}}) {
      r->w = Eigen::VectorXd::Zero(mpc->view.num_vars);
      r->lambda = Eigen::VectorXd::Zero(mpc->view.num_constraints);
      r->solution.struct_size = sizeof(clothmpc_solution);
      r->solution.w = r->w.data();
      r->solution.multipliers = r->lambda.data();
      solver->Solve(mpc->view, r->solution);
    }
    ASSERT_EQ(ra.solution.status, CLOTHMPC_SOLVE_OPTIMAL);
    ASSERT_EQ(rb.solution.status, CLOTHMPC_SOLVE_OPTIMAL);
    ExpectSameCost(mpc->problem(), rb.w, rb.solution.objective, ra.solution.objective, 1e-9,
                   "the configured build");
    EXPECT_LE((ra.w - rb.w).lpNorm<Eigen::Infinity>(), 1e-9);
    EXPECT_LE(mpc->problem().MaxLinkError(rb.w), 1e-8);
    ++solved;
  }
  EXPECT_GE(solved, 90);
}
#endif

}  // namespace
}  // namespace clothmpc::solver_sqp
