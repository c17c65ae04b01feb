#include "clothmpc/loader/components.h"

#include <cstddef>

#include "clothmpc/common/error.h"
#include "clothmpc/sdk/compat.h"

namespace clothmpc::loader {

namespace {
constexpr size_t kErrorCapacity = 2048;

// An out struct the plug-in filled must hold at least the fields it has had since it entered
// the ABI (core/sdk compat.h): what the host reads of it.
template <class Struct>
void ExpectFilled(const Struct& s, const std::string& who, const char* call) {
  if (s.struct_size < sdk::compat::MinimumSize<Struct>()) {
    throw RuntimeError(who + ": " + call + " filled " + std::to_string(s.struct_size) + " bytes, expected at least " +
                       std::to_string(sdk::compat::MinimumSize<Struct>()));
  }
}
}  // namespace

Component::Component(std::shared_ptr<const Plugin> plugin, const nlohmann::json& entry,
                     const nlohmann::json& context, const clothmpc_host_api* host)
    : plugin_(std::move(plugin)), buffer_(kErrorCapacity, '\0') {
  error_.message = buffer_.data();
  error_.capacity = static_cast<uint32_t>(buffer_.size());
  const auto* header = static_cast<const clothmpc_vtable_header*>(plugin_->vtable);
  const std::string entry_text = entry.dump();
  const std::string context_text = context.dump();
  buffer_[0] = '\0';
  instance_ = header->create(entry_text.c_str(), context_text.c_str(), host, &error_);
  if (instance_ == nullptr) {
    const std::string why = buffer_[0] != '\0' ? buffer_.data() : "no message";
    throw InputError(plugin_->name + " failed to create: " + why);
  }
}

Component::Component(std::shared_ptr<const Plugin> plugin, clothmpc_instance* adopted)
    : plugin_(std::move(plugin)), instance_(adopted), buffer_(kErrorCapacity, '\0') {
  error_.message = buffer_.data();
  error_.capacity = static_cast<uint32_t>(buffer_.size());
}

Component::~Component() {
  if (instance_ != nullptr) {
    static_cast<const clothmpc_vtable_header*>(plugin_->vtable)->destroy(instance_);
  }
}

void Component::Check(clothmpc_status status, const char* call) const {
  if (status == CLOTHMPC_OK) return;
  const std::string why = buffer_[0] != '\0' ? buffer_.data() : "no message";
  buffer_[0] = '\0';
  throw RuntimeError(plugin_->name + ": " + call + ": " + why);
}

// --- model --------------------------------------------------------------------------------

ModelComponent::ModelComponent(std::shared_ptr<const Plugin> plugin, const nlohmann::json& entry,
                               const nlohmann::json& context, const clothmpc_host_api* host)
    : Component(plugin, entry, context, host),
      vt_(static_cast<const clothmpc_model_vtable*>(plugin->vtable)) {
  info_.struct_size = sizeof(info_);
  Check(vt_->get_info(self(), &info_, error()), "get_info");
  ExpectFilled(info_, name(), "get_info");
}

ModelComponent::ModelComponent(std::shared_ptr<const Plugin> plugin, clothmpc_instance* instance)
    : Component(plugin, instance), vt_(static_cast<const clothmpc_model_vtable*>(plugin->vtable)) {
  info_.struct_size = sizeof(info_);
  Check(vt_->get_info(self(), &info_, error()), "get_info");
  ExpectFilled(info_, name(), "get_info");
}

void ModelComponent::Reset(const Eigen::VectorXd& state) {
  Check(vt_->reset(self(), state.data(), static_cast<uint32_t>(state.size()), error()), "reset");
}

Eigen::VectorXd ModelComponent::State() const {
  Eigen::VectorXd x(6 * num_nodes());
  Check(vt_->get_state(self(), x.data(), static_cast<uint32_t>(x.size()), error()), "get_state");
  return x;
}

void ModelComponent::Step(const clothmpc_grasp& grasp, double dt_s) {
  Check(vt_->step(self(), &grasp, dt_s, error()), "step");
}

void ModelComponent::SetExternalForce(const Eigen::VectorXd& force_N) {
  Check(vt_->set_external_force(self(), force_N.data(), static_cast<uint32_t>(force_N.size()),
                                error()),
        "set_external_force");
}

std::vector<std::string> ModelComponent::ParamNames() const {
  std::vector<std::string> names;
  for (uint32_t i = 0; i < static_cast<uint32_t>(info_.num_params); ++i) {
    const char* n = vt_->param_name(self(), i);
    names.emplace_back(n ? n : ("param" + std::to_string(i)));
  }
  return names;
}

Eigen::VectorXd ModelComponent::Params() const {
  Eigen::VectorXd p(info_.num_params);
  Check(vt_->get_params(self(), p.data(), static_cast<uint32_t>(p.size()), error()),
        "get_params");
  return p;
}

void ModelComponent::SetParams(const Eigen::VectorXd& values) {
  Check(vt_->set_params(self(), values.data(), static_cast<uint32_t>(values.size()), error()),
        "set_params");
}

bool ModelComponent::TakesNodeMass() const {
  return CLOTHMPC_HAS_ENTRY(vt_, clothmpc_model_vtable, set_node_mass);
}

void ModelComponent::SetNodeMass(const Eigen::VectorXd& extra_kg) {
  if (!TakesNodeMass()) {
    throw RuntimeError(name() + " cannot take extra node masses (it has no set_node_mass, clothmpc SDK 1.3)");
  }
  Check(vt_->set_node_mass(self(), extra_kg.data(), static_cast<uint32_t>(extra_kg.size()), error()), "set_node_mass");
}

bool ModelComponent::SetsState() const {
  return CLOTHMPC_HAS_ENTRY(vt_, clothmpc_model_vtable, set_state);
}

void ModelComponent::SetState(const Eigen::VectorXd& state) {
  if (!SetsState()) {
    throw RuntimeError(name() + " cannot set a state without a reset (it has no set_state, clothmpc SDK 1.4)");
  }
  Check(vt_->set_state(self(), state.data(), static_cast<uint32_t>(state.size()), error()), "set_state");
}

ModelComponent::Linear ModelComponent::GetLinear() const {
  if (!is_linear() || vt_->get_linear == nullptr) {
    throw RuntimeError(name() + " is not a linear model; the COM must be linear");
  }
  const int ns = 6 * num_nodes();
  Linear lin;
  lin.A.resize(ns, ns);
  lin.B.resize(ns, 6);
  lin.C.resize(6, ns);
  lin.f.resize(ns);
  clothmpc_linear_model out{};
  out.struct_size = sizeof(out);
  out.A = lin.A.data();
  out.B = lin.B.data();
  out.C = lin.C.data();
  out.f = lin.f.data();
  Check(vt_->get_linear(self(), &out, error()), "get_linear");
  lin.ts_s = out.ts_s;
  return lin;
}

// --- solver -------------------------------------------------------------------------------

SolverComponent::SolverComponent(std::shared_ptr<const Plugin> plugin,
                                 const nlohmann::json& entry, const nlohmann::json& context,
                                 const clothmpc_host_api* host)
    : Component(plugin, entry, context, host),
      vt_(static_cast<const clothmpc_solver_vtable*>(plugin->vtable)) {}

void SolverComponent::Solve(const clothmpc_problem& problem, clothmpc_solution& solution) {
  Check(vt_->solve(self(), &problem, &solution, error()), "solve");
}

// --- observer -----------------------------------------------------------------------------

ObserverComponent::ObserverComponent(std::shared_ptr<const Plugin> plugin,
                                     const nlohmann::json& entry, const nlohmann::json& context,
                                     const clothmpc_host_api* host)
    : Component(plugin, entry, context, host),
      vt_(static_cast<const clothmpc_observer_vtable*>(plugin->vtable)) {
  info_.struct_size = sizeof(info_);
  Check(vt_->get_info(self(), &info_, error()), "get_info");
  ExpectFilled(info_, name(), "get_info");
}

void ObserverComponent::Reset(const Eigen::VectorXd& state, int n_rows, int n_cols, double t_s) {
  Check(vt_->reset(self(), state.data(), static_cast<uint32_t>(state.size()), n_rows, n_cols, t_s,
                   error()),
        "reset");
}

void ObserverComponent::Predict(const clothmpc_grasp& applied, double t_s) {
  Check(vt_->predict(self(), &applied, t_s, error()), "predict");
}

int ObserverComponent::Correct(const clothmpc_measurement& m, double t_now_s,
                               clothmpc_measurement* filtered) {
  int32_t outcome = CLOTHMPC_FEEDBACK_INVALID;
  Check(vt_->correct(self(), &m, t_now_s, filtered, &outcome, error()), "correct");
  return outcome;
}

Eigen::VectorXd ObserverComponent::Estimate(int state_size) const {
  Eigen::VectorXd x(state_size);
  Check(vt_->get_estimate(self(), x.data(), static_cast<uint32_t>(x.size()), error()),
        "get_estimate");
  return x;
}

// --- robot --------------------------------------------------------------------------------

RobotComponent::RobotComponent(std::shared_ptr<const Plugin> plugin, const nlohmann::json& entry,
                               const nlohmann::json& context, const clothmpc_host_api* host)
    : Component(plugin, entry, context, host),
      vt_(static_cast<const clothmpc_robot_vtable*>(plugin->vtable)) {}

void RobotComponent::Reset(const clothmpc_robot_command& initial) {
  Check(vt_->reset(self(), &initial, error()), "reset");
}

void RobotComponent::Command(const clothmpc_robot_command& command) {
  Check(vt_->command(self(), &command, error()), "command");
}

void RobotComponent::Advance(double dt_s) { Check(vt_->advance(self(), dt_s, error()), "advance"); }

clothmpc_robot_state RobotComponent::State() const {
  clothmpc_robot_state s{};
  s.struct_size = sizeof(s);
  Check(vt_->get_state(self(), &s, error()), "get_state");
  ExpectFilled(s, name(), "get_state");
  return s;
}

// --- sensor -------------------------------------------------------------------------------

SensorComponent::SensorComponent(std::shared_ptr<const Plugin> plugin,
                                 const nlohmann::json& entry, const nlohmann::json& context,
                                 const clothmpc_host_api* host)
    : Component(plugin, entry, context, host),
      vt_(static_cast<const clothmpc_sensor_vtable*>(plugin->vtable)) {
  info_.struct_size = sizeof(info_);
  Check(vt_->get_info(self(), &info_, error()), "get_info");
  ExpectFilled(info_, name(), "get_info");
}

void SensorComponent::Sense(const clothmpc_cloth_view& truth, const clothmpc_pose* X_WT) {
  Check(vt_->sense(self(), &truth, X_WT, error()), "sense");
}

bool SensorComponent::Poll(double t_now_s, clothmpc_measurement& out) {
  int32_t available = 0;
  Check(vt_->poll(self(), t_now_s, &out, &available, error()), "poll");
  return available != 0;
}

// --- effect -------------------------------------------------------------------------------

EffectComponent::EffectComponent(std::shared_ptr<const Plugin> plugin,
                                 const nlohmann::json& entry, const nlohmann::json& context,
                                 const clothmpc_host_api* host)
    : Component(plugin, entry, context, host),
      vt_(static_cast<const clothmpc_effect_vtable*>(plugin->vtable)) {
  info_.struct_size = sizeof(info_);
  Check(vt_->get_info(self(), &info_, error()), "get_info");
  ExpectFilled(info_, name(), "get_info");
  const bool has_node_mass = CLOTHMPC_HAS_ENTRY(vt_, clothmpc_effect_vtable, node_mass);
  if ((info_.hooks & CLOTHMPC_EFFECT_MASS) != 0 && !has_node_mass) {
    throw RuntimeError(name() + " declares the mass hook but has no node_mass (clothmpc SDK 1.3)");
  }
}

void EffectComponent::AddNodeMass(int n_rows, int n_cols, Eigen::VectorXd& extra_kg) {
  Check(vt_->node_mass(self(), n_rows, n_cols, extra_kg.data(), static_cast<uint32_t>(extra_kg.size()), error()),
        "node_mass");
}

void EffectComponent::Reset(const clothmpc_cloth_view& initial) {
  Check(vt_->reset(self(), &initial, error()), "reset");
}

void EffectComponent::AddForce(const clothmpc_cloth_view& cloth, Eigen::VectorXd& force_N) {
  Check(vt_->force(self(), &cloth, force_N.data(), static_cast<uint32_t>(force_N.size()), error()),
        "force");
}

clothmpc_grasp EffectComponent::TransformGrasp(const clothmpc_grasp& commanded, double t_s) {
  clothmpc_grasp out = commanded;
  Check(vt_->transform_grasp(self(), &commanded, t_s, &out, error()), "transform_grasp");
  return out;
}

void EffectComponent::TransformOutput(const clothmpc_cloth_view& cloth, Eigen::VectorXd& observed) {
  observed.resize(6 * cloth.n_rows * cloth.n_cols);
  Check(vt_->transform_output(self(), &cloth, observed.data(), static_cast<uint32_t>(observed.size()),
                              error()),
        "transform_output");
}

std::vector<std::string> EffectComponent::ParamNames() const {
  std::vector<std::string> names;
  for (uint32_t i = 0; i < static_cast<uint32_t>(info_.num_params); ++i) {
    const char* n = vt_->param_name(self(), i);
    names.emplace_back(n ? n : ("param" + std::to_string(i)));
  }
  return names;
}

Eigen::VectorXd EffectComponent::Params() const {
  Eigen::VectorXd p(info_.num_params);
  Check(vt_->get_params(self(), p.data(), static_cast<uint32_t>(p.size()), error()), "get_params");
  return p;
}

void EffectComponent::SetParams(const Eigen::VectorXd& values) {
  Check(vt_->set_params(self(), values.data(), static_cast<uint32_t>(values.size()), error()),
        "set_params");
}

}  // namespace clothmpc::loader
