// The host's model that wraps a model plug-in with effect plug-ins (effect_model.h). Private to
// host/runner: effect_model.cc turns it into a clothmpc_model_vtable, effect_linear.cc
// linearises the effects' forces into the wrapped model's linear matrices.
#ifndef CLOTHMPC_RUNNER_EFFECT_STACK_H_
#define CLOTHMPC_RUNNER_EFFECT_STACK_H_

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "clothmpc/loader/components.h"

namespace clothmpc::runner {

class EffectStack {
 public:
  /// `prefixes[i]` names effect i's parameters ("drag" -> "drag.linear_n_s_per_m3").
  EffectStack(std::unique_ptr<loader::ModelComponent> base,
              std::vector<std::unique_ptr<loader::EffectComponent>> effects,
              const std::vector<std::string>& prefixes);

  const std::string& name() const { return name_; }
  clothmpc_model_info Info() const;
  void Reset(const double* state, uint32_t length);
  void GetState(double* state, uint32_t length) const;
  /// Whether SetState works: the base sets a state and no effect transforms the output (an
  /// estimate is measured, so it would have to go back through the output hooks).
  bool SetsState() const;
  /// The base's set_state; the effects keep their rest geometry and their own state.
  void SetState(const double* state, uint32_t length);
  void Step(const clothmpc_grasp& grasp, double dt_s);
  void SetExternalForce(const double* force_N, uint32_t length);
  void GetParams(double* values, uint32_t length) const;
  void SetParams(const double* values, uint32_t length);
  const std::vector<std::string>& param_names() const { return param_names_; }
  /// The base model's matrices with the effects' forces linearised at the reset state
  /// (effect_linear.cc). @throws RuntimeError for a nonlinear model or after a step.
  void GetLinear(clothmpc_linear_model& out);

 private:
  clothmpc_cloth_view View(const Eigen::VectorXd& state, double t_s) const;
  /// Σ of the effects' forces at `state` (3N), without the host's.
  void EffectForces(const Eigen::VectorXd& state, double t_s, Eigen::VectorXd& force) const;
  void Report(const Eigen::VectorXd& state);  // the output hooks -> reported_
  void RequireReset(const char* call) const;
  void CheckLength(uint32_t got, Eigen::Index expected, const char* call) const;
  loader::ModelComponent::Linear Linearise();
  /// Throws unless every actuation and sensing effect is the identity (zero magnitude), which
  /// it finds by driving each one with probe commands or states and resetting it after.
  void RequireIdentityHooks();
  void ApplyNodeMass();  // the effects' extra point masses -> the base's set_node_mass

  std::unique_ptr<loader::ModelComponent> base_;
  std::vector<std::unique_ptr<loader::EffectComponent>> effects_;
  std::string name_;
  std::vector<std::string> param_names_;
  bool has_force_ = false, has_grasp_ = false, has_output_ = false, has_mass_ = false;  // some effect has the hook
  int n_ = 0;                     // nodes
  bool is_reset_ = false, stepped_ = false;
  double t_s_ = 0;                // the wrapped model's time (0 at reset)
  Eigen::VectorXd initial_;       // the base's state right after reset
  Eigen::VectorXd reported_;      // what get_state returns (after the output hooks)
  Eigen::VectorXd host_force_;    // set_external_force of the host, for the next step only
  bool host_force_set_ = false;
  Eigen::VectorXd force_buffer_, work_;
  std::optional<loader::ModelComponent::Linear> linear_;  // per reset (effect_linear.cc)
};

}  // namespace clothmpc::runner

#endif  // CLOTHMPC_RUNNER_EFFECT_STACK_H_
