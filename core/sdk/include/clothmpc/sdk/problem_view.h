// A checked C++ view of a clothmpc_problem for solver plug-ins: each call goes through the
// host's callback and throws sdk::Error when the host reports a failure.
#ifndef CLOTHMPC_SDK_PROBLEM_VIEW_H_
#define CLOTHMPC_SDK_PROBLEM_VIEW_H_

#include <cmath>
#include <sstream>
#include <string>

#include "clothmpc/sdk/abi.h"
#include "clothmpc/sdk/compat.h"
#include "clothmpc/sdk/error.h"

namespace clothmpc::sdk {

class ProblemView {
 public:
  explicit ProblemView(const clothmpc_problem& problem) : p_(problem) {
    // What a problem has held since 1.0; fields a later minor appends are read through
    // compat::Covers, so a host of an older minor still drives a newer solver.
    if (p_.struct_size < compat::MinimumSize<clothmpc_problem>()) {
      throw Error("problem struct of " + std::to_string(p_.struct_size) + " bytes, expected " +
                  std::to_string(compat::MinimumSize<clothmpc_problem>()));
    }
    if (p_.num_vars <= 0) throw Error("problem with no variables");
  }
  int num_vars() const { return p_.num_vars; }
  int num_constraints() const { return p_.num_constraints; }
  const clothmpc_problem& raw() const { return p_; }
  bool has_flag(uint32_t flag) const { return (p_.flags & flag) != 0; }

  double Objective(const double* w) const {
    double f = 0.0;
    Check(p_.eval_f(p_.user, w, &f), "eval_f");
    return f;
  }
  void Gradient(const double* w, double* grad) const {
    Check(p_.eval_grad_f(p_.user, w, grad), "eval_grad_f");
  }
  void Constraints(const double* w, double* g) const {
    if (p_.num_constraints > 0) Check(p_.eval_g(p_.user, w, g), "eval_g");
  }
  /// Dense row-major num_constraints x num_vars.
  void Jacobian(const double* w, double* jac) const {
    if (p_.num_constraints > 0) Check(p_.eval_jac_g(p_.user, w, jac), "eval_jac_g");
  }
  /// Dense full symmetric column-major num_vars x num_vars.
  void LagrangianHessian(const double* w, double obj_factor, const double* lambda,
                         double* hess) const {
    Check(p_.eval_hess_lag(p_.user, w, obj_factor, lambda, hess), "eval_hess_lag");
  }
  bool ShouldStop() const { return p_.should_stop != nullptr && p_.should_stop(p_.user) != 0; }

  /// Checks what every solver needs of the host (misuse: always on, values in the message,
  /// prefixed by `who`, e.g. "solver/ipopt: "): the solution struct, the pointers the solver
  /// will read, var_lb <= var_ub, a finite initial guess, con_lb <= con_ub.
  /// @throws Error naming the first problem found.
  void CheckUsable(const clothmpc_solution& solution, const std::string& who,
                   bool needs_hessian) const {
    if (solution.struct_size < compat::MinimumSize<clothmpc_solution>()) {
      throw Error(who + "solution struct of " + std::to_string(solution.struct_size) +
                  " bytes, expected " + std::to_string(compat::MinimumSize<clothmpc_solution>()) + ".");
    }
    const long long n = p_.num_vars, m = p_.num_constraints;
    if (m < 0) throw Error(who + "num_constraints = " + std::to_string(m) + " < 0.");
    auto require = [&](bool present, const char* what) {
      if (!present) throw Error(who + "problem." + what + " is NULL.");
    };
    require(solution.w != nullptr, "solution.w");
    require(p_.var_lb != nullptr, "var_lb");
    require(p_.var_ub != nullptr, "var_ub");
    require(p_.initial_guess != nullptr, "initial_guess");
    require(p_.eval_f != nullptr, "eval_f");
    require(p_.eval_grad_f != nullptr, "eval_grad_f");
    if (needs_hessian) require(p_.eval_hess_lag != nullptr, "eval_hess_lag");
    if (m > 0) {
      require(p_.con_lb != nullptr, "con_lb");
      require(p_.con_ub != nullptr, "con_ub");
      require(p_.eval_g != nullptr, "eval_g");
      require(p_.eval_jac_g != nullptr, "eval_jac_g");
    }
    for (long long i = 0; i < n; ++i) {
      if (!(p_.var_lb[i] <= p_.var_ub[i])) {
        throw Error(who + "var_lb[" + std::to_string(i) + "] = " + Number(p_.var_lb[i]) +
                    " > var_ub[" + std::to_string(i) + "] = " + Number(p_.var_ub[i]) + ".");
      }
      if (!std::isfinite(p_.initial_guess[i])) {
        throw Error(who + "initial_guess[" + std::to_string(i) + "] = " +
                    Number(p_.initial_guess[i]) + " is not finite.");
      }
    }
    for (long long i = 0; i < m; ++i) {
      if (!(p_.con_lb[i] <= p_.con_ub[i])) {
        throw Error(who + "con_lb[" + std::to_string(i) + "] = " + Number(p_.con_lb[i]) +
                    " > con_ub[" + std::to_string(i) + "] = " + Number(p_.con_ub[i]) + ".");
      }
    }
  }

  /// 17 significant digits: enough to tell any two doubles apart in a message.
  static std::string Number(double v) {
    std::ostringstream s;
    s.precision(17);
    s << v;
    return s.str();
  }

 private:
  static void Check(int32_t rc, const char* what) {
    if (rc != 0) throw Error(std::string("host callback ") + what + " failed");
  }
  const clothmpc_problem& p_;
};

}  // namespace clothmpc::sdk

#endif  // CLOTHMPC_SDK_PROBLEM_VIEW_H_
