// Typed, owning handles over plug-in instances. Each call goes through the C vtable and turns
// a failure status into RuntimeError("<plugin name>: <message>"). A handle keeps its plug-in
// library alive and destroys its instance through the library that made it.
#ifndef CLOTHMPC_LOADER_COMPONENTS_H_
#define CLOTHMPC_LOADER_COMPONENTS_H_

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "clothmpc/loader/registry.h"
#include "clothmpc/sdk/abi.h"

namespace clothmpc::loader {

/// Common part: the plug-in, the instance, an error buffer.
class Component {
 public:
  Component(const Component&) = delete;
  Component& operator=(const Component&) = delete;
  virtual ~Component();
  const std::string& name() const { return plugin_->name; }
  const Plugin& plugin() const { return *plugin_; }

 protected:
  /// Creates the instance. @throws InputError "<name> failed to create: <message>".
  Component(std::shared_ptr<const Plugin> plugin, const nlohmann::json& entry,
            const nlohmann::json& context, const clothmpc_host_api* host);
  /// Takes ownership of an instance made elsewhere with `plugin`'s vtable (the host's own
  /// vtables, e.g. a model wrapped with effects); destroyed through that vtable.
  Component(std::shared_ptr<const Plugin> plugin, clothmpc_instance* adopted);
  /// Throws RuntimeError with the plug-in's message when status != OK.
  void Check(clothmpc_status status, const char* call) const;
  clothmpc_error* error() const { return &error_; }
  clothmpc_instance* self() const { return instance_; }

 private:
  std::shared_ptr<const Plugin> plugin_;
  clothmpc_instance* instance_ = nullptr;
  mutable std::vector<char> buffer_;
  mutable clothmpc_error error_{};
};

class ModelComponent final : public Component {
 public:
  ModelComponent(std::shared_ptr<const Plugin> plugin, const nlohmann::json& entry,
                 const nlohmann::json& context, const clothmpc_host_api* host = nullptr);
  /// Adopts `instance` of `plugin`'s model vtable (see Component). @throws RuntimeError when
  /// get_info fails.
  ModelComponent(std::shared_ptr<const Plugin> plugin, clothmpc_instance* instance);
  const clothmpc_model_info& info() const { return info_; }
  int n_rows() const { return info_.n_rows; }
  int n_cols() const { return info_.n_cols; }
  int num_nodes() const { return info_.n_rows * info_.n_cols; }
  bool is_linear() const { return info_.is_linear != 0; }
  void Reset(const Eigen::VectorXd& state);
  Eigen::VectorXd State() const;
  void Step(const clothmpc_grasp& grasp, double dt_s);
  void SetExternalForce(const Eigen::VectorXd& force_N);
  std::vector<std::string> ParamNames() const;
  Eigen::VectorXd Params() const;
  void SetParams(const Eigen::VectorXd& values);

  /// The linear model x+ = A x + B u + ts f, y = C x (local frame).
  struct Linear {
    Eigen::MatrixXd A, B, C;
    Eigen::VectorXd f;
    double ts_s = 0;
  };
  /// @throws RuntimeError when the model is not linear.
  Linear GetLinear() const;
  /// Whether the model takes extra point masses (ABI 1.3 set_node_mass).
  bool TakesNodeMass() const;
  /// Extra point masses [kg] (N) with weight and inertia. @throws RuntimeError when the model
  /// cannot (TakesNodeMass false), naming it.
  void SetNodeMass(const Eigen::VectorXd& extra_kg);
  /// Whether the model sets a state without a new rest shape (ABI 1.4 set_state).
  bool SetsState() const;
  /// Positions and velocities (6N, world), keeping the rest geometry of the last Reset.
  /// @throws RuntimeError when the model cannot (SetsState false), naming it.
  void SetState(const Eigen::VectorXd& state);

 private:
  const clothmpc_model_vtable* vt_;
  clothmpc_model_info info_{};
};

class SolverComponent final : public Component {
 public:
  SolverComponent(std::shared_ptr<const Plugin> plugin, const nlohmann::json& entry,
                  const nlohmann::json& context, const clothmpc_host_api* host = nullptr);
  /// Solves; `solution` buffers are the caller's.
  void Solve(const clothmpc_problem& problem, clothmpc_solution& solution);

 private:
  const clothmpc_solver_vtable* vt_;
};

class ObserverComponent final : public Component {
 public:
  ObserverComponent(std::shared_ptr<const Plugin> plugin, const nlohmann::json& entry,
                    const nlohmann::json& context, const clothmpc_host_api* host = nullptr);
  const clothmpc_observer_info& info() const { return info_; }
  void Reset(const Eigen::VectorXd& state, int n_rows, int n_cols, double t_s);
  void Predict(const clothmpc_grasp& applied, double t_s);
  int Correct(const clothmpc_measurement& m, double t_now_s, clothmpc_measurement* filtered);
  Eigen::VectorXd Estimate(int state_size) const;

 private:
  const clothmpc_observer_vtable* vt_;
  clothmpc_observer_info info_{};
};

class RobotComponent final : public Component {
 public:
  RobotComponent(std::shared_ptr<const Plugin> plugin, const nlohmann::json& entry,
                 const nlohmann::json& context, const clothmpc_host_api* host = nullptr);
  void Reset(const clothmpc_robot_command& initial);
  void Command(const clothmpc_robot_command& command);
  void Advance(double dt_s);
  clothmpc_robot_state State() const;

 private:
  const clothmpc_robot_vtable* vt_;
};

class SensorComponent final : public Component {
 public:
  SensorComponent(std::shared_ptr<const Plugin> plugin, const nlohmann::json& entry,
                  const nlohmann::json& context, const clothmpc_host_api* host = nullptr);
  const clothmpc_sensor_info& info() const { return info_; }
  void Sense(const clothmpc_cloth_view& truth, const clothmpc_pose* X_WT);
  /// Returns false when nothing is due; `out` buffers are the caller's.
  bool Poll(double t_now_s, clothmpc_measurement& out);

 private:
  const clothmpc_sensor_vtable* vt_;
  clothmpc_sensor_info info_{};
};

class EffectComponent final : public Component {
 public:
  EffectComponent(std::shared_ptr<const Plugin> plugin, const nlohmann::json& entry,
                  const nlohmann::json& context, const clothmpc_host_api* host = nullptr);
  const clothmpc_effect_info& info() const { return info_; }
  bool Has(uint32_t hook) const { return (info_.hooks & hook) != 0; }
  /// Starts the effect over from the model's initial state (6N, world).
  void Reset(const clothmpc_cloth_view& initial);
  /// Adds the effect's nodal forces (3N) for `cloth` into `force_N`.
  void AddForce(const clothmpc_cloth_view& cloth, Eigen::VectorXd& force_N);
  clothmpc_grasp TransformGrasp(const clothmpc_grasp& commanded, double t_s);
  /// Writes the reported state (6N) for `cloth` into `observed` (must not alias cloth.state).
  void TransformOutput(const clothmpc_cloth_view& cloth, Eigen::VectorXd& observed);
  std::vector<std::string> ParamNames() const;
  Eigen::VectorXd Params() const;
  void SetParams(const Eigen::VectorXd& values);
  /// With the CLOTHMPC_EFFECT_MASS hook: adds the effect's extra point masses into extra_kg (N).
  void AddNodeMass(int n_rows, int n_cols, Eigen::VectorXd& extra_kg);

 private:
  const clothmpc_effect_vtable* vt_;
  clothmpc_effect_info info_{};
};

/// Creates a component of kind T::kind from an entry {"plugin": ..., ...}.
template <class T>
std::unique_ptr<T> Create(const Registry& registry, int kind, const nlohmann::json& entry,
                          const nlohmann::json& context, const clothmpc_host_api* host = nullptr) {
  const Plugin& p = registry.Get(kind, entry.at("plugin").get<std::string>());
  for (const auto& shared : registry.plugins()) {
    if (shared.get() == &p) return std::make_unique<T>(shared, entry, context, host);
  }
  return nullptr;
}

}  // namespace clothmpc::loader

#endif  // CLOTHMPC_LOADER_COMPONENTS_H_
