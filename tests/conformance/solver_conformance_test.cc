// Every solver plug-in against one shared library of problems (the OMPL/Drake pattern). The
// plug-ins are loaded with dlopen and driven through clothmpc_plugin_entry and the C vtable
// only, exactly as the host does; the problems' callbacks are written here.
#include <dlfcn.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <iomanip>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "clothmpc/sdk/abi.h"

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using nlohmann::json;
using RowMajorMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// ---------------------------------------------------------------------------------------------
// Loading plug-ins as the host does.
// ---------------------------------------------------------------------------------------------

// A plug-in library, opened once and never closed (the host never relies on dlclose).
const clothmpc_plugin_descriptor& LoadDescriptor(const std::string& path) {
  static std::map<std::string, const clothmpc_plugin_descriptor*> loaded;
  auto found = loaded.find(path);
  if (found != loaded.end()) return *found->second;
  void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (handle == nullptr) throw std::runtime_error(std::string("dlopen: ") + dlerror());
  void* symbol = dlsym(handle, CLOTHMPC_ENTRY_SYMBOL);
  if (symbol == nullptr) throw std::runtime_error(path + " has no " CLOTHMPC_ENTRY_SYMBOL);
  const auto entry = reinterpret_cast<clothmpc_plugin_entry_fn>(symbol);
  const clothmpc_plugin_descriptor* descriptor = entry();
  loaded[path] = descriptor;
  return *descriptor;
}

const clothmpc_solver_vtable& SolverVtable(const clothmpc_plugin_descriptor& d) {
  return *static_cast<const clothmpc_solver_vtable*>(d.vtable);
}

constexpr const char kContext[] = R"({"ts_s": 0.02, "seed": 7, "role": "solver"})";

// One instance of a solver plug-in, destroyed by the library that made it.
class SolverInstance {
 public:
  SolverInstance(const std::string& path, const std::string& config)
      : vtable_(SolverVtable(LoadDescriptor(path))) {
    clothmpc_error error{message_, sizeof(message_)};
    message_[0] = '\0';
    instance_ = vtable_.create(config.c_str(), kContext, nullptr, &error);
  }
  ~SolverInstance() {
    if (instance_ != nullptr) vtable_.destroy(instance_);
  }
  SolverInstance(const SolverInstance&) = delete;
  SolverInstance& operator=(const SolverInstance&) = delete;

  bool ok() const { return instance_ != nullptr; }
  /// The message of the last failing call.
  std::string message() const { return message_; }

  clothmpc_status Solve(const clothmpc_problem& problem, clothmpc_solution& solution) {
    clothmpc_error error{message_, sizeof(message_)};
    message_[0] = '\0';
    return vtable_.solve(instance_, &problem, &solution, &error);
  }

 private:
  const clothmpc_solver_vtable& vtable_;
  clothmpc_instance* instance_ = nullptr;
  char message_[1024];
};

// ---------------------------------------------------------------------------------------------
// The shared problem library: min w'Pw + q'w + c0  s.t.  lb <= w <= ub,
// con_lb <= w'A_i w + b_i'w + c_i <= con_ub (A_i = 0 for a linear row).
// ---------------------------------------------------------------------------------------------

struct TestProblem {
  std::string name;
  MatrixXd P;
  VectorXd q;
  double c0 = 0.0;
  std::vector<MatrixXd> A;  // empty matrix: linear row
  std::vector<VectorXd> b;
  std::vector<double> c;
  std::vector<double> var_lb, var_ub, con_lb, con_ub, x0;
  std::vector<double> lambda0;  // empty: the host has no multipliers
  // should_stop() returns 1 from its `stop_from_call`-th call on (0: never).
  int stop_from_call = 0;
  mutable int stop_calls = 0;

  int n() const { return static_cast<int>(q.size()); }
  int m() const { return static_cast<int>(b.size()); }

  double F(const VectorXd& w) const { return w.dot(P * w) + q.dot(w) + c0; }
  double G(int i, const VectorXd& w) const {
    const double quadratic = A[i].size() == 0 ? 0.0 : w.dot(A[i] * w);
    return quadratic + b[i].dot(w) + c[i];
  }

  void AddLinear(const VectorXd& row, double constant, double lb, double ub) {
    A.emplace_back();
    b.push_back(row);
    c.push_back(constant);
    con_lb.push_back(lb);
    con_ub.push_back(ub);
  }

  static const TestProblem& Self(void* user) { return *static_cast<const TestProblem*>(user); }
  static VectorXd In(const TestProblem& p, const double* w) {
    return Eigen::Map<const VectorXd>(w, p.n());
  }

  static int32_t EvalF(void* user, const double* w, double* f) {
    const TestProblem& p = Self(user);
    *f = p.F(In(p, w));
    return 0;
  }
  static int32_t EvalGrad(void* user, const double* w, double* grad) {
    const TestProblem& p = Self(user);
    Eigen::Map<VectorXd>(grad, p.n()) = 2.0 * p.P * In(p, w) + p.q;
    return 0;
  }
  static int32_t EvalG(void* user, const double* w, double* g) {
    const TestProblem& p = Self(user);
    const VectorXd x = In(p, w);
    for (int i = 0; i < p.m(); ++i) g[i] = p.G(i, x);
    return 0;
  }
  static int32_t EvalJac(void* user, const double* w, double* jac) {
    const TestProblem& p = Self(user);
    const VectorXd x = In(p, w);
    Eigen::Map<RowMajorMatrix> J(jac, p.m(), p.n());
    for (int i = 0; i < p.m(); ++i) {
      VectorXd row = p.b[i];
      if (p.A[i].size() != 0) row += 2.0 * p.A[i] * x;
      J.row(i) = row.transpose();
    }
    return 0;
  }
  static int32_t EvalHess(void* user, const double* /*w*/, double obj_factor,
                          const double* lambda, double* hess) {
    const TestProblem& p = Self(user);
    Eigen::Map<MatrixXd> H(hess, p.n(), p.n());  // column-major, full symmetric
    H = 2.0 * obj_factor * p.P;
    for (int i = 0; i < p.m(); ++i) {
      if (p.A[i].size() != 0) H += 2.0 * lambda[i] * p.A[i];
    }
    return 0;
  }
  static int32_t ShouldStop(void* user) {
    const TestProblem& p = Self(user);
    ++p.stop_calls;
    return p.stop_from_call > 0 && p.stop_calls >= p.stop_from_call ? 1 : 0;
  }

  clothmpc_problem View(double time_limit_s = 0.0) const {
    clothmpc_problem v{};
    v.struct_size = sizeof(v);
    v.num_vars = n();
    v.num_constraints = m();
    v.var_lb = var_lb.data();
    v.var_ub = var_ub.data();
    v.con_lb = con_lb.data();
    v.con_ub = con_ub.data();
    v.initial_guess = x0.data();
    v.initial_multipliers = lambda0.empty() ? nullptr : lambda0.data();
    v.flags = CLOTHMPC_PROBLEM_HESSIAN_CONSTANT | CLOTHMPC_PROBLEM_CONSTRAINTS_QUADRATIC;
    v.time_limit_s = time_limit_s;
    v.user = const_cast<TestProblem*>(this);
    v.eval_f = &EvalF;
    v.eval_grad_f = &EvalGrad;
    v.eval_g = &EvalG;
    v.eval_jac_g = &EvalJac;
    v.eval_hess_lag = &EvalHess;
    v.should_stop = &ShouldStop;
    return v;
  }
};

// A random symmetric positive definite matrix with eigenvalues in about scale * [0.05, 4].
MatrixXd RandomSpd(int n, double scale, std::mt19937& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  MatrixXd B(n, n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) B(i, j) = normal(rng);
  }
  return scale * (B * B.transpose() / n + 0.05 * MatrixXd::Identity(n, n));
}

VectorXd RandomVector(int n, double half_width, std::mt19937& rng) {
  std::uniform_real_distribution<double> uniform(-half_width, half_width);
  VectorXd v(n);
  for (int i = 0; i < n; ++i) v(i) = uniform(rng);
  return v;
}

// (1) Strictly convex QP in a box; the unconstrained minimiser lies outside it in several
// coordinates, so those bounds are active.
TestProblem BoxQp() {
  std::mt19937 rng(11);
  TestProblem p;
  p.name = "box_qp";
  const int n = 20;
  p.P = RandomSpd(n, 1.0, rng);
  const VectorXd unconstrained = RandomVector(n, 2.0, rng);
  p.q = -2.0 * p.P * unconstrained;
  p.var_lb.assign(n, -1.0);
  p.var_ub.assign(n, 1.0);
  p.x0.assign(n, 0.0);
  return p;
}

// (2) QP with linear equalities and no bounds at all (-/+HUGE_VAL).
TestProblem EqualityQp() {
  std::mt19937 rng(12);
  TestProblem p;
  p.name = "equality_qp";
  const int n = 12;
  p.P = RandomSpd(n, 1.0, rng);
  p.q = RandomVector(n, 1.0, rng);
  for (int i = 0; i < 4; ++i) {
    const double rhs = RandomVector(1, 1.0, rng)(0);
    p.AddLinear(RandomVector(n, 1.0, rng), 0.0, rhs, rhs);
  }
  p.var_lb.assign(n, -HUGE_VAL);
  p.var_ub.assign(n, HUGE_VAL);
  p.x0.assign(n, 0.0);
  return p;
}

// (2b) QP with one-sided and two-sided linear inequalities, some of them active.
TestProblem InequalityQp() {
  std::mt19937 rng(13);
  TestProblem p;
  p.name = "inequality_qp";
  const int n = 10;
  p.P = RandomSpd(n, 1.0, rng);
  const VectorXd unconstrained = RandomVector(n, 1.5, rng);
  p.q = -2.0 * p.P * unconstrained;
  for (int i = 0; i < 5; ++i) {
    const VectorXd row = RandomVector(n, 1.0, rng);
    const double at_unconstrained = row.dot(unconstrained);
    // Rows 0, 1: two-sided ranges that exclude the unconstrained minimiser; 2, 3: one-sided;
    // 4: a range that contains it (inactive).
    if (i < 2) p.AddLinear(row, 0.0, at_unconstrained - 2.0, at_unconstrained - 0.5);
    if (i == 2) p.AddLinear(row, 0.0, -HUGE_VAL, at_unconstrained - 0.3);
    if (i == 3) p.AddLinear(row, 0.0, at_unconstrained + 0.3, HUGE_VAL);
    if (i == 4) p.AddLinear(row, 0.0, at_unconstrained - 5.0, at_unconstrained + 5.0);
  }
  p.var_lb.assign(n, -2.0);
  p.var_ub.assign(n, 2.0);
  p.x0.assign(n, 0.0);
  return p;
}

// (3)/(4) The MPC of docs/method.md §2.1 in condensed form: w = [u_0; ...; u_{Hp-1}], each
// u_j = [xL, xR, yL, yR, zL, zR] (m per step), a quadratic cost with a random SPD Hessian of
// the MPC's scale (~1e-3), the box |w_i| <= box and, for i = 1..Hp, the rigid link
// ||d0 + sum_{j<i} (u_R,j - u_L,j)||^2 - l^2 = 0 with d0 = (0.3, 0, 0), l = 0.3.
// The reference moves both corners together with a small differential part, as a folding
// reference does, so the feasible set near it has one local minimum.
TestProblem RigidLink(int hp, double box, bool infeasible_start, uint32_t seed) {
  std::mt19937 rng(seed);
  TestProblem p;
  p.name = "rigid_link_hp" + std::to_string(hp) + (infeasible_start ? "_tight_box" : "");
  const int n = 6 * hp;
  p.P = RandomSpd(n, 1e-3, rng);
  VectorXd reference(n);
  for (int j = 0; j < hp; ++j) {
    const VectorXd together = RandomVector(3, 0.03, rng);
    const VectorXd apart = RandomVector(3, 0.01, rng);
    for (int axis = 0; axis < 3; ++axis) {
      reference(6 * j + 2 * axis) = together(axis) - 0.5 * apart(axis);      // left
      reference(6 * j + 2 * axis + 1) = together(axis) + 0.5 * apart(axis);  // right
    }
  }
  // (w - r)'P(w - r) = w'Pw - 2 r'P w + r'P r
  p.q = -2.0 * p.P * reference;
  p.c0 = reference.dot(p.P * reference);
  const double d0[3] = {0.3, 0.0, 0.0};
  const double l = 0.3;
  for (int i = 1; i <= hp; ++i) {
    MatrixXd Ai = MatrixXd::Zero(n, n);
    VectorXd bi = VectorXd::Zero(n);
    for (int axis = 0; axis < 3; ++axis) {
      VectorXd e = VectorXd::Zero(n);  // e'w = sum_{j<i} (u_R - u_L) along `axis`
      for (int j = 0; j < i; ++j) {
        e(6 * j + 2 * axis) = -1.0;
        e(6 * j + 2 * axis + 1) = 1.0;
      }
      Ai += e * e.transpose();
      bi += 2.0 * d0[axis] * e;
    }
    p.A.push_back(Ai);
    p.b.push_back(bi);
    p.c.push_back(d0[0] * d0[0] + d0[1] * d0[1] + d0[2] * d0[2] - l * l);
    p.con_lb.push_back(0.0);
    p.con_ub.push_back(0.0);
  }
  p.var_lb.assign(n, -box);
  p.var_ub.assign(n, box);
  if (!infeasible_start) {
    // The authors' initial guess: the reference increments (inside the box, off the link).
    p.x0.resize(n);
    for (int k = 0; k < n; ++k) p.x0[k] = std::clamp(reference(k), -box, box);
    // A host that warm-starts passes the shifted multipliers; zeros exercise that path.
    p.lambda0.assign(hp, 0.0);
  } else {
    // Far off the link (the corners pulled 2 cm apart per step) and partly outside the box.
    const VectorXd noise = RandomVector(n, 0.02, rng);
    p.x0.resize(n);
    for (int k = 0; k < n; ++k) p.x0[k] = 1.5 * reference(k) + noise(k);
  }
  return p;
}

std::vector<TestProblem> ProblemLibrary() {
  std::vector<TestProblem> problems;
  problems.push_back(BoxQp());
  problems.push_back(EqualityQp());
  problems.push_back(InequalityQp());
  problems.push_back(RigidLink(5, 0.05, false, 21));
  problems.push_back(RigidLink(15, 0.05, false, 22));
  problems.push_back(RigidLink(5, 0.02, true, 23));
  problems.push_back(RigidLink(15, 0.02, true, 24));
  return problems;
}

const TestProblem& FindProblem(const std::string& name) {
  static const std::vector<TestProblem> library = ProblemLibrary();
  for (const TestProblem& p : library) {
    if (p.name == name) return p;
  }
  throw std::runtime_error("no problem " + name);
}

std::vector<std::string> ProblemNames() {
  std::vector<std::string> names;
  for (const TestProblem& p : ProblemLibrary()) names.push_back(p.name);
  return names;
}

// ---------------------------------------------------------------------------------------------
// The solver configurations under test: every solver plug-in, with its defaults and with the
// alternatives it offers for this problem class.
// ---------------------------------------------------------------------------------------------

struct SolverCase {
  std::string name;
  std::string path;
  std::string config;
  // Ipopt's tol when the objective is left unscaled (the authors' setting), else 0; see
  // CostAllowance().
  double unscaled_barrier_tol = 0.0;
};

// gtest prints parameters in failure messages and test lists: by name, not by bytes.
void PrintTo(const SolverCase& solver_case, std::ostream* os) { *os << solver_case.name; }

std::vector<SolverCase> SolverCases() {
  return {
      // The authors' configuration (docs/method.md §2.1).
      {"ipopt", CLOTHMPC_SOLVER_IPOPT_PATH, R"({"plugin": "solver/ipopt"})", 1e-8},
      {"ipopt_limited_memory", CLOTHMPC_SOLVER_IPOPT_PATH,
       R"({"plugin": "solver/ipopt", "hessian_approximation": "limited-memory"})", 1e-8},
      // The MPC cost is ~1e-8..1e-3 with gradients ~1e-5, while Ipopt's stopping test is
      // absolute (slack * z <= tol per bound): unscaled, the barrier leaves 1e-3..1e-1 of the
      // cost on the table (CostAllowance). Scaled by 1e6 it reaches the optimum to 1e-6.
      // Ipopt's gradient-based scaling only ever scales down, and
      // nlp_scaling_obj_target_gradient sees a zero gradient at the reference-increment start.
      {"ipopt_scaled", CLOTHMPC_SOLVER_IPOPT_PATH,
       R"({"plugin": "solver/ipopt", "options": {"obj_scaling_factor": 1e6}})"},
      {"nlopt_slsqp", CLOTHMPC_SOLVER_NLOPT_PATH, R"({"plugin": "solver/nlopt"})"},
      // clothmpc's own structure-exploiting SQP (plugins/solver_sqp).
      {"sqp", CLOTHMPC_SOLVER_SQP_PATH, R"({"plugin": "solver/sqp"})"},
      {"sqp_objective_hessian", CLOTHMPC_SOLVER_SQP_PATH,
       R"({"plugin": "solver/sqp", "hessian": "objective"})"},
      {"sqp_no_warm_start", CLOTHMPC_SOLVER_SQP_PATH,
       R"({"plugin": "solver/sqp", "active_set_warm_start": false})"},
  };
}

// What one solve returned.
struct Outcome {
  clothmpc_status rc = CLOTHMPC_ERROR;
  std::string message;
  clothmpc_solution solution{};
  std::vector<double> w, multipliers;
};

Outcome SolveOnce(SolverInstance& solver, const TestProblem& problem, double time_limit_s = 0.0) {
  Outcome out;
  out.w.assign(problem.n(), std::nan(""));
  out.multipliers.assign(problem.m(), std::nan(""));
  out.solution.struct_size = sizeof(clothmpc_solution);
  out.solution.w = out.w.data();
  out.solution.multipliers = problem.m() > 0 ? out.multipliers.data() : nullptr;
  out.solution.status = -1;
  out.solution.iterations = -1;
  problem.stop_calls = 0;
  const clothmpc_problem view = problem.View(time_limit_s);
  out.rc = solver.Solve(view, out.solution);
  out.message = solver.message();
  return out;
}

Outcome SolveWith(const SolverCase& solver_case, const TestProblem& problem) {
  SolverInstance solver(solver_case.path, solver_case.config);
  if (!solver.ok()) throw std::runtime_error(solver_case.name + ": " + solver.message());
  return SolveOnce(solver, problem);
}

// Cached: every (solver, problem) pair is solved once and shared by the tests below.
const Outcome& Solved(const SolverCase& solver_case, const std::string& problem) {
  static std::map<std::string, Outcome> cache;
  const std::string key = solver_case.name + "/" + problem;
  auto found = cache.find(key);
  if (found == cache.end()) {
    found = cache.emplace(key, SolveWith(solver_case, FindProblem(problem))).first;
  }
  return found->second;
}

bool Converged(int32_t status) {
  return status == CLOTHMPC_SOLVE_OPTIMAL || status == CLOTHMPC_SOLVE_ACCEPTABLE;
}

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
  EXPECT_EQ(SolverVtable(d).struct_size, sizeof(clothmpc_solver_vtable));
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
            "solver/ipopt: unknown key /tolerance; known keys: hessian_approximation, max_iter, "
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
            "solver/nlopt: unknown key /max_eval; known keys: algorithm, constraint_tol, "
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

TEST(SolverSettings, SqpRejectsBadKeys) {
  EXPECT_EQ(CreateError(CLOTHMPC_SOLVER_SQP_PATH, R"({"tolerance": 1e-6})"),
            "solver/sqp: unknown key /tolerance; known keys: active_set_warm_start, hessian, "
            "max_iter, tol.");
  EXPECT_EQ(CreateError(CLOTHMPC_SOLVER_SQP_PATH, R"({"tol": 0})"),
            "solver/sqp: /tol = 0; expected a number in (0, 1).");
  EXPECT_EQ(CreateError(CLOTHMPC_SOLVER_SQP_PATH, R"({"hessian": "bfgs"})"),
            "solver/sqp: /hessian = \"bfgs\"; expected one of \"exact\", \"objective\".");
}

}  // namespace
