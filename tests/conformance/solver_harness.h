// The solver suite's harness: solver plug-ins loaded as the host loads them (dlopen, the entry
// symbol, the C vtable only), the library of problems with their callbacks written here, and
// the solver cases the suite runs (every solver plug-in discovered, plus the variants its record
// in entries.json names). Shared by the suite (clothmpc_conformance) and the tests of the
// shipped solvers' own settings (solver_settings_test).
#ifndef CLOTHMPC_TESTS_CONFORMANCE_SOLVER_HARNESS_H_
#define CLOTHMPC_TESTS_CONFORMANCE_SOLVER_HARNESS_H_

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
#include "conformance.h"

namespace clothmpc::conformance {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using nlohmann::json;
using RowMajorMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// ---------------------------------------------------------------------------------------------
// Loading plug-ins as the host does.
// ---------------------------------------------------------------------------------------------

// A plug-in library, opened once and never closed (the host never relies on dlclose).
inline const clothmpc_plugin_descriptor& LoadDescriptor(const std::string& path) {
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

inline const clothmpc_solver_vtable& SolverVtable(const clothmpc_plugin_descriptor& d) {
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
inline MatrixXd RandomSpd(int n, double scale, std::mt19937& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  MatrixXd B(n, n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) B(i, j) = normal(rng);
  }
  return scale * (B * B.transpose() / n + 0.05 * MatrixXd::Identity(n, n));
}

inline VectorXd RandomVector(int n, double half_width, std::mt19937& rng) {
  std::uniform_real_distribution<double> uniform(-half_width, half_width);
  VectorXd v(n);
  for (int i = 0; i < n; ++i) v(i) = uniform(rng);
  return v;
}

// (1) Strictly convex QP in a box; the unconstrained minimiser lies outside it in several
// coordinates, so those bounds are active.
inline TestProblem BoxQp() {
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
inline TestProblem EqualityQp() {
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
inline TestProblem InequalityQp() {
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
inline TestProblem RigidLink(int hp, double box, bool infeasible_start, uint32_t seed) {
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

inline std::vector<TestProblem> ProblemLibrary() {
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

inline const TestProblem& FindProblem(const std::string& name) {
  static const std::vector<TestProblem> library = ProblemLibrary();
  for (const TestProblem& p : library) {
    if (p.name == name) return p;
  }
  throw std::runtime_error("no problem " + name);
}

inline std::vector<std::string> ProblemNames() {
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
inline void PrintTo(const SolverCase& solver_case, std::ostream* os) { *os << solver_case.name; }

// Every solver plug-in found on the conformance path (discovered, not listed), with its entry;
// then the variants its record in entries.json names (other settings of the same plug-in).
inline std::vector<SolverCase> SolverCases() {
  std::vector<SolverCase> cases;
  for (const Plugin& p : OfKind(CLOTHMPC_KIND_SOLVER)) {
    const nlohmann::json record = Record(p);
    const std::string short_name = p.name.substr(p.name.find('/') + 1);
    cases.push_back({short_name, p.path, Entry(p).dump(), record.value("unscaled_barrier_tol", 0.0)});
    for (const nlohmann::json& v : record.value("variants", nlohmann::json::array())) {
      nlohmann::json entry = Entry(p);
      entry.merge_patch(v.at("entry"));
      cases.push_back({short_name + "_" + v.at("name").get<std::string>(), p.path, entry.dump(),
                       v.value("unscaled_barrier_tol", 0.0)});
    }
  }
  return cases;
}

// What one solve returned.
struct Outcome {
  clothmpc_status rc = CLOTHMPC_ERROR;
  std::string message;
  clothmpc_solution solution{};
  std::vector<double> w, multipliers;
};

inline Outcome SolveOnce(SolverInstance& solver, const TestProblem& problem, double time_limit_s = 0.0) {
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

inline Outcome SolveWith(const SolverCase& solver_case, const TestProblem& problem) {
  SolverInstance solver(solver_case.path, solver_case.config);
  if (!solver.ok()) throw std::runtime_error(solver_case.name + ": " + solver.message());
  return SolveOnce(solver, problem);
}

// Cached: every (solver, problem) pair is solved once and shared by the tests below.
inline const Outcome& Solved(const SolverCase& solver_case, const std::string& problem) {
  static std::map<std::string, Outcome> cache;
  const std::string key = solver_case.name + "/" + problem;
  auto found = cache.find(key);
  if (found == cache.end()) {
    found = cache.emplace(key, SolveWith(solver_case, FindProblem(problem))).first;
  }
  return found->second;
}

inline bool Converged(int32_t status) {
  return status == CLOTHMPC_SOLVE_OPTIMAL || status == CLOTHMPC_SOLVE_ACCEPTABLE;
}

}  // namespace clothmpc::conformance

#endif  // CLOTHMPC_TESTS_CONFORMANCE_SOLVER_HARNESS_H_
