// Every solver plug-in found against one shared library of problems (the OMPL/Drake pattern):
// convergence to a feasible point with stationary multipliers, agreement on the optimal cost,
// the host's time limit and stop request, the descriptor, and misuse reported with the values.
#include "clothmpc/sdk/compat.h"
#include "solver_harness.h"

namespace clothmpc::conformance {
namespace {

// ---------------------------------------------------------------------------------------------
// Every solver x every problem.
// ---------------------------------------------------------------------------------------------

class SolverOnProblem
    : public ::testing::TestWithParam<std::tuple<SolverCase, std::string>> {};

TEST_P(SolverOnProblem, ConvergesToAFeasiblePoint) {
  const auto& [solver_case, problem_name] = GetParam();
  const TestProblem& problem = FindProblem(problem_name);
  const Outcome& out = Solved(solver_case, problem_name);
  ASSERT_EQ(out.rc, CLOTHMPC_OK) << out.message;
  EXPECT_TRUE(Converged(out.solution.status)) << "status " << out.solution.status;

  const VectorXd w = Eigen::Map<const VectorXd>(out.w.data(), problem.n());
  // The box is a hard limit on the robot's per-step displacement: it must hold exactly (both
  // solvers return a point projected into it; 1e-9 only absorbs printing-level rounding).
  for (int i = 0; i < problem.n(); ++i) {
    EXPECT_GE(w(i), problem.var_lb[i] - 1e-9) << "w[" << i << "]";
    EXPECT_LE(w(i), problem.var_ub[i] + 1e-9) << "w[" << i << "]";
  }
  // Constraints to 1e-7 absolute: the link residual is in m^2 with l^2 = 0.09, so 1e-7 is a
  // width error below 0.2 um, far under anything the cloth model resolves.
  double worst = 0.0;
  for (int i = 0; i < problem.m(); ++i) {
    const double g = problem.G(i, w);
    EXPECT_GE(g, problem.con_lb[i] - 1e-7) << "g[" << i << "]";
    EXPECT_LE(g, problem.con_ub[i] + 1e-7) << "g[" << i << "]";
    worst = std::max({worst, problem.con_lb[i] - g, g - problem.con_ub[i]});
  }
  // The reported numbers describe the returned point (same callbacks, same point).
  EXPECT_DOUBLE_EQ(out.solution.objective, problem.F(w));
  EXPECT_NEAR(out.solution.max_constraint_violation, std::max(worst, 0.0), 1e-15);
  EXPECT_GE(out.solution.iterations, 0);
  EXPECT_GE(out.solution.solve_time_s, 0.0);
  for (double lambda : out.multipliers) EXPECT_TRUE(std::isfinite(lambda));
}

TEST_P(SolverOnProblem, ReturnsStationaryMultipliers) {
  // The multipliers the host shifts into the next warm start (L = f + lambda' g, as in
  // eval_hess_lag). On the variables away from their bounds, grad f + J' lambda = 0.
  const auto& [solver_case, problem_name] = GetParam();
  const TestProblem& problem = FindProblem(problem_name);
  const Outcome& out = Solved(solver_case, problem_name);
  ASSERT_EQ(out.rc, CLOTHMPC_OK) << out.message;
  const VectorXd w = Eigen::Map<const VectorXd>(out.w.data(), problem.n());
  VectorXd grad(problem.n());
  TestProblem::EvalGrad(const_cast<TestProblem*>(&problem), w.data(), grad.data());
  RowMajorMatrix jacobian(problem.m(), problem.n());
  if (problem.m() > 0) {
    TestProblem::EvalJac(const_cast<TestProblem*>(&problem), w.data(), jacobian.data());
  }
  VectorXd lambda = VectorXd::Zero(problem.m());
  for (int i = 0; i < problem.m(); ++i) lambda(i) = out.multipliers[i];
  const VectorXd residual = grad + jacobian.transpose() * lambda;
  const double scale = grad.lpNorm<Eigen::Infinity>();
  // Ipopt on the unscaled cost stops with bound multipliers z of slack * z <= tol (its
  // complementarity test), so up to tol / slack of each bound is part of the balance.
  const double mu = solver_case.unscaled_barrier_tol;
  for (int j = 0; j < problem.n(); ++j) {
    const double to_lb = w(j) - problem.var_lb[j], to_ub = problem.var_ub[j] - w(j);
    if (to_lb < 1e-7 || to_ub < 1e-7) continue;
    // 1e-4 of the largest gradient entry: the worst seen is ~6e-6 (the estimate from SLSQP's
    // point on the link problems), so this leaves a margin of ~15.
    EXPECT_LE(std::abs(residual(j)), 1e-4 * scale + mu / to_lb + mu / to_ub) << "j = " << j;
  }
}

std::string CaseName(const ::testing::TestParamInfo<std::tuple<SolverCase, std::string>>& info) {
  return std::get<0>(info.param).name + "_" + std::get<1>(info.param);
}

INSTANTIATE_TEST_SUITE_P(AllSolvers, SolverOnProblem,
                         ::testing::Combine(::testing::ValuesIn(SolverCases()),
                                            ::testing::ValuesIn(ProblemNames())),
                         CaseName);

// ---------------------------------------------------------------------------------------------
// The solvers agree with each other on every problem.
// ---------------------------------------------------------------------------------------------

class SolversAgree : public ::testing::TestWithParam<std::string> {};

// Interior-point slack in the cost of a solver that runs Ipopt on the unscaled objective. Ipopt
// stops once its barrier parameter reaches mu = tol / (barrier_tol_factor + 1) = tol / 11; the
// last barrier problem is centred, so each finite bound or inequality side keeps s * z ~ mu
// and the cost sits about (number of sides) * mu above the optimum (the duality gap). On the
// MPC's scale that is 1e-3..1e-1 of the cost, which is what the authors' runs had.
double CostAllowance(const SolverCase& solver_case, const TestProblem& problem) {
  if (solver_case.unscaled_barrier_tol == 0.0) return 0.0;
  int sides = 0;
  for (int i = 0; i < problem.n(); ++i) {
    sides += std::isfinite(problem.var_lb[i]) + std::isfinite(problem.var_ub[i]);
  }
  for (int i = 0; i < problem.m(); ++i) {
    if (problem.con_lb[i] != problem.con_ub[i]) {
      sides += std::isfinite(problem.con_lb[i]) + std::isfinite(problem.con_ub[i]);
    }
  }
  return sides * solver_case.unscaled_barrier_tol / 11.0;
}

TEST_P(SolversAgree, OnTheOptimalCost) {
  const TestProblem& problem = FindProblem(GetParam());
  const std::vector<SolverCase> cases = SolverCases();
  for (size_t i = 0; i < cases.size(); ++i) {
    for (size_t k = i + 1; k < cases.size(); ++k) {
      const Outcome& a = Solved(cases[i], GetParam());
      const Outcome& b = Solved(cases[k], GetParam());
      ASSERT_EQ(a.rc, CLOTHMPC_OK) << a.message;
      ASSERT_EQ(b.rc, CLOTHMPC_OK) << b.message;
      // Relative 1e-6: the same local minimum (convex cost; one minimum of the link manifold
      // near the reference), reached to the solvers' tolerances, plus the barrier slack of a
      // solver that runs on the unscaled cost.
      const double fa = a.solution.objective, fb = b.solution.objective;
      const double allowed = 1e-6 * std::max(std::abs(fa), std::abs(fb)) +
                             CostAllowance(cases[i], problem) + CostAllowance(cases[k], problem);
      EXPECT_LE(std::abs(fa - fb), allowed)
          << std::setprecision(17) << cases[i].name << " " << fa << " vs " << cases[k].name
          << " " << fb;
    }
  }
}


INSTANTIATE_TEST_SUITE_P(AllProblems, SolversAgree, ::testing::ValuesIn(ProblemNames()),
                         [](const ::testing::TestParamInfo<std::string>& info) {
                           return info.param;
                         });

// ---------------------------------------------------------------------------------------------
// Limits and cancellation: a status, never an error.
// ---------------------------------------------------------------------------------------------

class SolverStops : public ::testing::TestWithParam<SolverCase> {};

TEST_P(SolverStops, AtATinyTimeLimit) {
  SolverInstance solver(GetParam().path, GetParam().config);
  ASSERT_TRUE(solver.ok()) << solver.message();
  const TestProblem& problem = FindProblem("rigid_link_hp15_tight_box");
  const Outcome out = SolveOnce(solver, problem, 1e-6);
  ASSERT_EQ(out.rc, CLOTHMPC_OK) << out.message;
  EXPECT_THAT(out.solution.status,
              ::testing::AnyOf(CLOTHMPC_SOLVE_TIME_LIMIT, CLOTHMPC_SOLVE_CANCELLED));
  // "Quickly", without timing anything: the solver gives up at its first check (Ipopt's first
  // intermediate callback; NLopt's first evaluations), so few iterations/evaluations ran.
  EXPECT_LE(out.solution.iterations, 3);
  EXPECT_TRUE(std::isfinite(out.solution.objective));
  EXPECT_TRUE(std::isfinite(out.solution.max_constraint_violation));
  for (double v : out.w) EXPECT_TRUE(std::isfinite(v));
}

TEST_P(SolverStops, WhenTheHostAsksBeforeTheStart) {
  SolverInstance solver(GetParam().path, GetParam().config);
  ASSERT_TRUE(solver.ok()) << solver.message();
  TestProblem problem = FindProblem("rigid_link_hp15_tight_box");
  problem.stop_from_call = 1;
  const Outcome out = SolveOnce(solver, problem);
  ASSERT_EQ(out.rc, CLOTHMPC_OK) << out.message;
  EXPECT_EQ(out.solution.status, CLOTHMPC_SOLVE_CANCELLED);
  EXPECT_EQ(out.solution.iterations, 0);
  EXPECT_TRUE(std::isfinite(out.solution.objective));
  for (double v : out.w) EXPECT_TRUE(std::isfinite(v));
}

TEST_P(SolverStops, WhenTheHostAsksMidSolve) {
  SolverInstance solver(GetParam().path, GetParam().config);
  ASSERT_TRUE(solver.ok()) << solver.message();
  TestProblem problem = FindProblem("rigid_link_hp15_tight_box");
  problem.stop_from_call = 4;
  const Outcome out = SolveOnce(solver, problem);
  ASSERT_EQ(out.rc, CLOTHMPC_OK) << out.message;
  EXPECT_EQ(out.solution.status, CLOTHMPC_SOLVE_CANCELLED);
  // should_stop() is polled once per Ipopt iteration / NLopt evaluation.
  EXPECT_LE(out.solution.iterations, 4);
  EXPECT_GE(problem.stop_calls, 4);
  for (double v : out.w) EXPECT_TRUE(std::isfinite(v));
}

TEST_P(SolverStops, AndSolvesAgainAfterwards) {
  SolverInstance solver(GetParam().path, GetParam().config);
  ASSERT_TRUE(solver.ok()) << solver.message();
  TestProblem problem = FindProblem("rigid_link_hp5");
  problem.stop_from_call = 2;
  ASSERT_EQ(SolveOnce(solver, problem).solution.status, CLOTHMPC_SOLVE_CANCELLED);
  problem.stop_from_call = 0;
  const Outcome again = SolveOnce(solver, problem);
  ASSERT_EQ(again.rc, CLOTHMPC_OK) << again.message;
  EXPECT_TRUE(Converged(again.solution.status));
  // Same instance, same problem, fresh start: the same answer as a fresh instance.
  EXPECT_DOUBLE_EQ(again.solution.objective,
                   Solved(GetParam(), "rigid_link_hp5").solution.objective);
}

INSTANTIATE_TEST_SUITE_P(AllSolvers, SolverStops, ::testing::ValuesIn(SolverCases()),
                         [](const ::testing::TestParamInfo<SolverCase>& info) {
                           return info.param.name;
                         });

// ---------------------------------------------------------------------------------------------
// Descriptors and schemas.
// ---------------------------------------------------------------------------------------------

class SolverDescriptor : public ::testing::TestWithParam<SolverCase> {};

TEST_P(SolverDescriptor, IsASolverOfThisAbi) {
  const clothmpc_plugin_descriptor& d = LoadDescriptor(GetParam().path);
  EXPECT_EQ(d.struct_size, sizeof(clothmpc_plugin_descriptor));
  EXPECT_EQ(d.abi_major, CLOTHMPC_ABI_MAJOR);
  EXPECT_EQ(d.kind, CLOTHMPC_KIND_SOLVER);
  EXPECT_GE(SolverVtable(d).struct_size, sdk::compat::LayoutOf(CLOTHMPC_KIND_SOLVER).RequiredSize());
  EXPECT_THAT(std::string(d.name), ::testing::StartsWith("solver/"));
}

TEST_P(SolverDescriptor, SchemaDefaultsAreTheConstructorDefaults) {
  const clothmpc_plugin_descriptor& d = LoadDescriptor(GetParam().path);
  const json schema = json::parse(d.params_schema_json);
  ASSERT_EQ(schema.at("type"), "object");
  EXPECT_EQ(schema.at("additionalProperties"), false);
  // What the host does: fill every default, then add the selector.
  json filled = json::object();
  for (const auto& [key, property] : schema.at("properties").items()) {
    ASSERT_TRUE(property.contains("default")) << key;
    ASSERT_TRUE(property.contains("description")) << key;
    filled[key] = property.at("default");
  }
  filled["plugin"] = d.name;
  SolverInstance from_defaults(GetParam().path, filled.dump());
  ASSERT_TRUE(from_defaults.ok()) << from_defaults.message();
  SolverInstance bare(GetParam().path, R"({"plugin": ")" + std::string(d.name) + R"("})");
  ASSERT_TRUE(bare.ok()) << bare.message();
  const TestProblem& problem = FindProblem("rigid_link_hp5");
  const Outcome a = SolveOnce(from_defaults, problem);
  const Outcome b = SolveOnce(bare, problem);
  ASSERT_EQ(a.rc, CLOTHMPC_OK) << a.message;
  ASSERT_EQ(b.rc, CLOTHMPC_OK) << b.message;
  EXPECT_EQ(a.w, b.w);  // bit for bit: the same settings
}

INSTANTIATE_TEST_SUITE_P(AllSolvers, SolverDescriptor, ::testing::ValuesIn(SolverCases()),
                         [](const ::testing::TestParamInfo<SolverCase>& info) {
                           return info.param.name;
                         });

// ---------------------------------------------------------------------------------------------
// Misuse by the host is an error with the values in the message.
// ---------------------------------------------------------------------------------------------

class SolverMisuse : public ::testing::TestWithParam<SolverCase> {};

TEST_P(SolverMisuse, IsReportedWithTheValues) {
  SolverInstance solver(GetParam().path, GetParam().config);
  ASSERT_TRUE(solver.ok()) << solver.message();
  const std::string prefix = std::string(LoadDescriptor(GetParam().path).name) + ": ";

  TestProblem crossed = FindProblem("box_qp");
  crossed.var_lb[3] = 2.0;
  Outcome out = SolveOnce(solver, crossed);
  EXPECT_EQ(out.rc, CLOTHMPC_ERROR);
  EXPECT_EQ(out.message, prefix + "var_lb[3] = 2 > var_ub[3] = 1.");

  const TestProblem& problem = FindProblem("box_qp");
  std::vector<double> w(problem.n());
  clothmpc_solution old_solution{};
  old_solution.struct_size = sizeof(clothmpc_solution) - 8;
  old_solution.w = w.data();
  const clothmpc_problem view = problem.View();
  EXPECT_EQ(solver.Solve(view, old_solution), CLOTHMPC_ERROR);
  EXPECT_EQ(solver.message(), prefix + "solution struct of " +
                                  std::to_string(sizeof(clothmpc_solution) - 8) +
                                  " bytes, expected " +
                                  std::to_string(sizeof(clothmpc_solution)) + ".");
}

TEST_P(SolverMisuse, AFailingHostCallbackIsAnErrorNotAStatus) {
  SolverInstance solver(GetParam().path, GetParam().config);
  ASSERT_TRUE(solver.ok()) << solver.message();
  const TestProblem& problem = FindProblem("rigid_link_hp5");
  std::vector<double> w(problem.n()), lambda(problem.m());
  clothmpc_solution solution{};
  solution.struct_size = sizeof(solution);
  solution.w = w.data();
  solution.multipliers = lambda.data();
  clothmpc_problem view = problem.View();
  view.eval_jac_g = [](void*, const double*, double*) -> int32_t { return 3; };
  EXPECT_EQ(solver.Solve(view, solution), CLOTHMPC_ERROR);
  EXPECT_EQ(solver.message(), "host callback eval_jac_g failed");
}

INSTANTIATE_TEST_SUITE_P(AllSolvers, SolverMisuse, ::testing::ValuesIn(SolverCases()),
                         [](const ::testing::TestParamInfo<SolverCase>& info) {
                           return info.param.name;
                         });

}  // namespace

namespace {

// A third party's run may hold no solver: then these suites have nothing to run.
GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(SolverOnProblem);
GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(SolversAgree);
GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(SolverStops);
GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(SolverDescriptor);
GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(SolverMisuse);

}  // namespace
}  // namespace clothmpc::conformance
