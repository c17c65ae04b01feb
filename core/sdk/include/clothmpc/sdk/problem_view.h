// A checked C++ view of a clothmpc_problem for solver plug-ins: each call goes through the
// host's callback and throws sdk::Error when the host reports a failure.
#ifndef CLOTHMPC_SDK_PROBLEM_VIEW_H_
#define CLOTHMPC_SDK_PROBLEM_VIEW_H_

#include <string>

#include "clothmpc/sdk/abi.h"
#include "clothmpc/sdk/plugin.h"

namespace clothmpc::sdk {

class ProblemView {
 public:
  explicit ProblemView(const clothmpc_problem& problem) : p_(problem) {
    if (p_.struct_size < sizeof(clothmpc_problem)) {
      throw Error("problem struct of " + std::to_string(p_.struct_size) + " bytes, expected " +
                  std::to_string(sizeof(clothmpc_problem)));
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

 private:
  static void Check(int32_t rc, const char* what) {
    if (rc != 0) throw Error(std::string("host callback ") + what + " failed");
  }
  const clothmpc_problem& p_;
};

}  // namespace clothmpc::sdk

#endif  // CLOTHMPC_SDK_PROBLEM_VIEW_H_
