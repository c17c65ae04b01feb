// The shipped solvers' own settings (solver/ipopt, solver/nlopt, solver/sqp): bad entries fail at
// create() (or, for what depends on the problem, at solve()) with a message naming the key.
// Loaded as the host loads them, through the conformance harness.
#include "solver_harness.h"

namespace clothmpc::conformance {
namespace {

// ---------------------------------------------------------------------------------------------
// Bad settings fail at create() (or, for what depends on the problem, at solve()) with a
// message naming the key; the messages are pinned.
// ---------------------------------------------------------------------------------------------

std::string CreateError(const std::string& path, const std::string& config) {
  SolverInstance solver(path, config);
  EXPECT_FALSE(solver.ok()) << config;
  return solver.message();
}

TEST(SolverSettings, IpoptRejectsAnUnknownOption) {
  EXPECT_EQ(CreateError(CLOTHMPC_SOLVER_IPOPT_PATH, R"({"options": {"bogus_option": 1}})"),
            "solver/ipopt: /options/bogus_option is not an Ipopt 3.11.9 option.");
  EXPECT_EQ(CreateError(CLOTHMPC_SOLVER_IPOPT_PATH, R"({"options": {"mu_stratgy": "adaptive"}})"),
            "solver/ipopt: /options/mu_stratgy is not an Ipopt 3.11.9 option (did you mean "
            "mu_strategy?).");
}

TEST(SolverSettings, IpoptRejectsABadOptionValue) {
  EXPECT_EQ(CreateError(CLOTHMPC_SOLVER_IPOPT_PATH, R"({"options": {"mu_strategy": "fast"}})"),
            "solver/ipopt: /options/mu_strategy = \"fast\" is rejected by Ipopt; expected one of "
            "\"monotone\", \"adaptive\".");
  EXPECT_EQ(CreateError(CLOTHMPC_SOLVER_IPOPT_PATH, R"({"options": {"mu_init": -1}})"),
            "solver/ipopt: /options/mu_init = -1 is rejected by Ipopt; expected a number in "
            "(0, +inf).");
  EXPECT_EQ(CreateError(CLOTHMPC_SOLVER_IPOPT_PATH, R"({"options": {"mu_init": "big"}})"),
            "solver/ipopt: /options/mu_init = \"big\"; Ipopt expects a number.");
  EXPECT_EQ(CreateError(CLOTHMPC_SOLVER_IPOPT_PATH, R"({"options": {"tol": 1e-6}})"),
            "solver/ipopt: /options/tol is managed by the plug-in; set it with /tol.");
}

TEST(SolverSettings, IpoptRejectsAnOptionItCannotRun) {
  // ma27 is a registered value of linear_solver, but this Ipopt has only MUMPS: the probe
  // solve at create() catches it.
  EXPECT_EQ(CreateError(CLOTHMPC_SOLVER_IPOPT_PATH, R"({"options": {"linear_solver": "ma27"}})"),
            "solver/ipopt: /options/linear_solver = \"ma27\" is rejected by Ipopt 3.11.9 when it "
            "runs (Invalid_Option).");
}

TEST(SolverSettings, IpoptRejectsBadKeys) {
  EXPECT_EQ(CreateError(CLOTHMPC_SOLVER_IPOPT_PATH, R"({"tolerance": 1e-6})"),
            "solver/ipopt: unknown key /tolerance (did you mean \"tol\"?); known keys: hessian_approximation, max_iter, "
            "options, print_level, tol, warm_start.");
  EXPECT_EQ(CreateError(CLOTHMPC_SOLVER_IPOPT_PATH, R"({"tol": 0})"),
            "solver/ipopt: /tol = 0; expected a number > 0.");
  EXPECT_EQ(CreateError(CLOTHMPC_SOLVER_IPOPT_PATH, R"({"hessian_approximation": "bfgs"})"),
            "solver/ipopt: /hessian_approximation = \"bfgs\"; expected one of \"exact\", "
            "\"limited-memory\".");
}

TEST(SolverSettings, IpoptAcceptsValidFurtherOptions) {
  SolverInstance solver(CLOTHMPC_SOLVER_IPOPT_PATH,
                        R"({"options": {"mu_strategy": "adaptive", "acceptable_iter": 10,
                                        "bound_push": 0.001}})");
  EXPECT_TRUE(solver.ok()) << solver.message();
}

TEST(SolverSettings, NloptRejectsAnUnknownAlgorithm) {
  EXPECT_EQ(CreateError(CLOTHMPC_SOLVER_NLOPT_PATH, R"({"algorithm": "bfgs"})"),
            "solver/nlopt: /algorithm = \"bfgs\" is not a known algorithm; known: slsqp, auglag, "
            "auglag_eq, cobyla, isres, mma, ccsaq.");
  EXPECT_EQ(CreateError(CLOTHMPC_SOLVER_NLOPT_PATH, R"({"local_algorithm": "newton"})"),
            "solver/nlopt: /local_algorithm = \"newton\" is not a known local algorithm; known: "
            "slsqp, lbfgs, mma, ccsaq, tnewton, cobyla, bobyqa.");
}

TEST(SolverSettings, NloptRejectsBadKeys) {
  EXPECT_EQ(CreateError(CLOTHMPC_SOLVER_NLOPT_PATH, R"({"max_eval": 10})"),
            "solver/nlopt: unknown key /max_eval (did you mean \"maxeval\"?); known keys: algorithm, constraint_tol, "
            "ftol_abs, ftol_rel, local_algorithm, maxeval, xtol_rel.");
  EXPECT_EQ(CreateError(CLOTHMPC_SOLVER_NLOPT_PATH, R"({"maxeval": -1})"),
            "solver/nlopt: /maxeval = -1; expected an integer >= 0 (0: no limit).");
  EXPECT_EQ(CreateError(CLOTHMPC_SOLVER_NLOPT_PATH,
                        R"({"xtol_rel": 0, "ftol_rel": 0, "ftol_abs": 0, "maxeval": 0})"),
            "solver/nlopt: xtol_rel, ftol_rel, ftol_abs and maxeval are all 0, so NLopt would "
            "never stop; set a tolerance > 0 or maxeval >= 1.");
}

TEST(SolverSettings, NloptRejectsAnAlgorithmWithoutEqualitiesAtSolve) {
  SolverInstance solver(CLOTHMPC_SOLVER_NLOPT_PATH, R"({"algorithm": "mma"})");
  ASSERT_TRUE(solver.ok()) << solver.message();
  const Outcome out = SolveOnce(solver, FindProblem("rigid_link_hp5"));
  EXPECT_EQ(out.rc, CLOTHMPC_ERROR);
  EXPECT_EQ(out.message,
            "solver/nlopt: /algorithm = \"mma\" cannot handle the problem's 5 equality "
            "constraints (con_lb == con_ub); algorithms that can: slsqp, auglag, auglag_eq, "
            "cobyla, isres.");
  // Without equalities it is a valid choice.
  const Outcome box = SolveOnce(solver, FindProblem("box_qp"));
  ASSERT_EQ(box.rc, CLOTHMPC_OK) << box.message;
  EXPECT_TRUE(Converged(box.solution.status));
}

TEST(SolverSettings, NloptIsresNeedsFiniteBounds) {
  SolverInstance solver(CLOTHMPC_SOLVER_NLOPT_PATH, R"({"algorithm": "isres"})");
  ASSERT_TRUE(solver.ok()) << solver.message();
  const Outcome out = SolveOnce(solver, FindProblem("equality_qp"));
  EXPECT_EQ(out.rc, CLOTHMPC_ERROR);
  EXPECT_EQ(out.message,
            "solver/nlopt: /algorithm = \"isres\" needs finite bounds on every variable; "
            "variable 0 has [-inf, inf].");
}

TEST(SolverSettings, SqpRejectsBadKeys) {
  EXPECT_EQ(CreateError(CLOTHMPC_SOLVER_SQP_PATH, R"({"tolerance": 1e-6})"),
            "solver/sqp: unknown key /tolerance (did you mean \"tol\"?); known keys: active_set_warm_start, hessian, "
            "max_iter, tol.");
  EXPECT_EQ(CreateError(CLOTHMPC_SOLVER_SQP_PATH, R"({"tol": 0})"),
            "solver/sqp: /tol = 0; expected a number in (0, 1).");
  EXPECT_EQ(CreateError(CLOTHMPC_SOLVER_SQP_PATH, R"({"hessian": "bfgs"})"),
            "solver/sqp: /hessian = \"bfgs\"; expected one of \"exact\", \"objective\".");
}

}  // namespace
}  // namespace clothmpc::conformance
