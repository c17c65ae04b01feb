#include "clothmpc/runner/effect_model.h"

#include <algorithm>
#include <cstring>
#include <map>

#include "clothmpc/config/config.h"
#include "clothmpc/sdk/plugin.h"
#include "effect_stack.h"

namespace clothmpc::runner {
using nlohmann::json;

namespace {

constexpr uint32_t kKnownHooks =
    CLOTHMPC_EFFECT_FORCE | CLOTHMPC_EFFECT_GRASP | CLOTHMPC_EFFECT_OUTPUT | CLOTHMPC_EFFECT_MASS;

}  // namespace

// --- the wrapped model ----------------------------------------------------------------------

EffectStack::EffectStack(std::unique_ptr<loader::ModelComponent> base,
                         std::vector<std::unique_ptr<loader::EffectComponent>> effects,
                         const std::vector<std::string>& prefixes)
    : base_(std::move(base)), effects_(std::move(effects)), n_(base_->num_nodes()) {
  name_ = base_->name();
  param_names_ = base_->ParamNames();
  for (size_t i = 0; i < effects_.size(); ++i) {
    const loader::EffectComponent& e = *effects_[i];
    name_ += " + " + e.name();
    has_force_ = has_force_ || e.Has(CLOTHMPC_EFFECT_FORCE);
    has_grasp_ = has_grasp_ || e.Has(CLOTHMPC_EFFECT_GRASP);
    has_output_ = has_output_ || e.Has(CLOTHMPC_EFFECT_OUTPUT);
    has_mass_ = has_mass_ || e.Has(CLOTHMPC_EFFECT_MASS);
    for (const std::string& p : e.ParamNames()) param_names_.push_back(prefixes[i] + "." + p);
  }
  host_force_ = Eigen::VectorXd::Zero(3 * n_);
  force_buffer_ = Eigen::VectorXd::Zero(3 * n_);
  work_.resize(6 * n_);
  ApplyNodeMass();
}

void EffectStack::ApplyNodeMass() {
  if (!has_mass_) return;
  Eigen::VectorXd extra = Eigen::VectorXd::Zero(n_);
  for (auto& e : effects_) {
    if (e->Has(CLOTHMPC_EFFECT_MASS)) e->AddNodeMass(base_->n_rows(), base_->n_cols(), extra);
  }
  base_->SetNodeMass(extra);
}

clothmpc_model_info EffectStack::Info() const {
  clothmpc_model_info info = base_->info();
  info.struct_size = sizeof(info);
  info.num_params = static_cast<int32_t>(param_names_.size());
  // A linear model stays linear: force effects enter its matrices (effect_linear.cc); an
  // actuation or sensing effect has no place in them and get_linear refuses it unless it is
  // at zero magnitude (then the matrices are exact and nothing changes).
  info.is_linear = base_->is_linear() ? 1 : 0;
  return info;
}

clothmpc_cloth_view EffectStack::View(const Eigen::VectorXd& state, double t_s) const {
  clothmpc_cloth_view v{};
  v.struct_size = sizeof(v);
  v.n_rows = base_->n_rows();
  v.n_cols = base_->n_cols();
  v.state = state.data();
  v.t_s = t_s;
  return v;
}

void EffectStack::CheckLength(uint32_t got, Eigen::Index expected, const char* call) const {
  if (static_cast<Eigen::Index>(got) != expected) {
    throw RuntimeError(std::string("buffer of ") + std::to_string(got) + " doubles, expected " +
                       std::to_string(expected) + " (" + call + ")");
  }
}

void EffectStack::RequireReset(const char* call) const {
  if (!is_reset_) {
    throw RuntimeError(std::string(call) +
                       " before reset: the effects take their rest geometry from the initial "
                       "state; reset the model first");
  }
}

void EffectStack::Reset(const double* state, uint32_t length) {
  CheckLength(length, 6 * n_, "reset");
  base_->Reset(Eigen::Map<const Eigen::VectorXd>(state, 6 * n_));
  initial_ = base_->State();  // the state the model actually starts from
  t_s_ = 0;
  host_force_set_ = false;
  stepped_ = false;
  linear_.reset();
  const clothmpc_cloth_view view = View(initial_, 0.0);
  for (auto& e : effects_) e->Reset(view);
  is_reset_ = true;
  Report(initial_);
}

bool EffectStack::SetsState() const { return base_->SetsState() && !has_output_; }

void EffectStack::SetState(const double* state, uint32_t length) {
  RequireReset("set_state");
  CheckLength(length, 6 * n_, "set_state");
  if (!SetsState()) {
    throw RuntimeError(name_ + ": set_state needs a base that sets a state and no effect on the output");
  }
  base_->SetState(Eigen::Map<const Eigen::VectorXd>(state, 6 * n_));
  host_force_set_ = false;
  Report(base_->State());
}

void EffectStack::Report(const Eigen::VectorXd& state) {
  reported_ = state;
  if (!has_output_) return;
  for (auto& e : effects_) {
    if (!e->Has(CLOTHMPC_EFFECT_OUTPUT)) continue;
    e->TransformOutput(View(reported_, t_s_), work_);
    reported_.swap(work_);
  }
}

void EffectStack::GetState(double* state, uint32_t length) const {
  CheckLength(length, 6 * n_, "get_state");
  if (!is_reset_) {
    // Before the first reset the effects have no geometry: the model's own (context) state.
    const Eigen::VectorXd x = base_->State();
    std::copy(x.data(), x.data() + x.size(), state);
    return;
  }
  std::copy(reported_.data(), reported_.data() + reported_.size(), state);
}

void EffectStack::EffectForces(const Eigen::VectorXd& state, double t_s,
                               Eigen::VectorXd& force) const {
  const clothmpc_cloth_view view = View(state, t_s);
  for (const auto& e : effects_) {
    if (e->Has(CLOTHMPC_EFFECT_FORCE)) e->AddForce(view, force);
  }
}

void EffectStack::Step(const clothmpc_grasp& grasp, double dt_s) {
  RequireReset("step");
  const double t_next = t_s_ + dt_s;
  clothmpc_grasp applied = grasp;
  if (has_grasp_) {
    for (auto& e : effects_) {
      if (e->Has(CLOTHMPC_EFFECT_GRASP)) applied = e->TransformGrasp(applied, t_next);
    }
  }
  bool apply = host_force_set_;
  if (has_force_) {
    // The forces of the true state at the start of the step, held over the step as every
    // model's set_external_force does.
    if (host_force_set_) {
      force_buffer_ = host_force_;
    } else {
      force_buffer_.setZero();
    }
    EffectForces(base_->State(), t_s_, force_buffer_);
    // An all-zero sum is not handed on: a zero-magnitude effect leaves the run bit-identical.
    apply = apply || (force_buffer_.array() != 0.0).any();
    if (apply) base_->SetExternalForce(force_buffer_);
  } else if (apply) {
    base_->SetExternalForce(host_force_);
  }
  base_->Step(applied, dt_s);
  host_force_set_ = false;
  t_s_ = t_next;
  stepped_ = true;
  Report(base_->State());
}

void EffectStack::SetExternalForce(const double* force_N, uint32_t length) {
  CheckLength(length, 3 * n_, "set_external_force");
  host_force_ = Eigen::Map<const Eigen::VectorXd>(force_N, 3 * n_);
  host_force_set_ = true;
}

void EffectStack::GetParams(double* values, uint32_t length) const {
  CheckLength(length, static_cast<Eigen::Index>(param_names_.size()), "get_params");
  Eigen::Index at = 0;
  const Eigen::VectorXd base = base_->Params();
  std::copy(base.data(), base.data() + base.size(), values);
  at += base.size();
  for (const auto& e : effects_) {
    if (e->info().num_params == 0) continue;
    const Eigen::VectorXd p = e->Params();
    std::copy(p.data(), p.data() + p.size(), values + at);
    at += p.size();
  }
}

void EffectStack::SetParams(const double* values, uint32_t length) {
  CheckLength(length, static_cast<Eigen::Index>(param_names_.size()), "set_params");
  Eigen::VectorXd old(static_cast<Eigen::Index>(param_names_.size()));
  GetParams(old.data(), length);
  auto set = [&](const double* v) {
    Eigen::Index at = base_->info().num_params;
    if (at > 0) base_->SetParams(Eigen::Map<const Eigen::VectorXd>(v, at));
    for (auto& e : effects_) {
      const int k = e->info().num_params;
      if (k == 0) continue;
      e->SetParams(Eigen::Map<const Eigen::VectorXd>(v + at, k));
      at += k;
    }
  };
  try {
    set(values);
  } catch (...) {
    // All or nothing: a part that refused its values leaves every part as it was.
    try {
      set(old.data());
    } catch (...) {
    }
    throw;
  }
  ApplyNodeMass();  // the masses follow the effects' parameters
  linear_.reset();
}

// --- the C vtable of the wrapped model ---------------------------------------------------------

namespace {

// The wrapped model as an sdk::Model, so that the SDK's adapter (core/sdk adapters.h) makes its
// vtable with the checks every model plug-in gets. Made by the host only (MakeInstance).
class StackModel : public sdk::Model {
 public:
  // The adapter's create() needs this form; a stack is never made from an entry alone.
  StackModel(const json& /*entry*/, const sdk::Context& /*context*/) {
    throw sdk::Error("a model with effects is created by the host, not through create()");
  }
  explicit StackModel(std::unique_ptr<EffectStack> stack) : stack_(std::move(stack)), info_(stack_->Info()) {}

  int n_rows() const override { return info_.n_rows; }
  int n_cols() const override { return info_.n_cols; }
  double ts_s() const override { return info_.ts_s; }
  bool is_linear() const override { return info_.is_linear != 0; }
  void Reset(const double* state) override { stack_->Reset(state, Length(6)); }
  void GetState(double* state) const override { stack_->GetState(state, Length(6)); }
  void Step(const clothmpc_grasp& grasp, double dt_s) override { stack_->Step(grasp, dt_s); }
  void SetExternalForce(const double* force_N) override { stack_->SetExternalForce(force_N, Length(3)); }
  std::vector<std::string> ParamNames() const override { return stack_->param_names(); }
  std::vector<double> GetParams() const override {
    std::vector<double> values(stack_->param_names().size());
    stack_->GetParams(values.data(), static_cast<uint32_t>(values.size()));
    return values;
  }
  void SetParams(const std::vector<double>& values) override {
    stack_->SetParams(values.data(), static_cast<uint32_t>(values.size()));
  }
  void GetLinear(clothmpc_linear_model& out) const override { stack_->GetLinear(out); }

 protected:
  uint32_t Length(int per_node) const { return static_cast<uint32_t>(per_node * num_nodes()); }
  std::unique_ptr<EffectStack> stack_;

 private:
  clothmpc_model_info info_{};
};

// The stack has set_state exactly when its base has it and no effect is on the output.
class StackModelWithState final : public StackModel {
 public:
  using StackModel::StackModel;
  void SetState(const double* state) override { stack_->SetState(state, Length(6)); }
};

const clothmpc_model_vtable& Vtable(bool sets_state) {
  static const clothmpc_model_vtable plain = sdk::detail::MakeModelVtable<StackModel>();
  static const clothmpc_model_vtable with_state = sdk::detail::MakeModelVtable<StackModelWithState>();
  return sets_state ? with_state : plain;
}

// The handle the vtable's entries expect: the adapter's instance record around the stack.
clothmpc_instance* MakeInstance(std::unique_ptr<EffectStack> stack, const void** vtable) {
  const bool sets_state = stack->SetsState();
  auto instance = std::make_unique<sdk::detail::Instance<sdk::Model>>();
  if (sets_state) {
    instance->object = std::make_unique<StackModelWithState>(std::move(stack));
  } else {
    instance->object = std::make_unique<StackModel>(std::move(stack));
  }
  *vtable = &Vtable(sets_state);
  return reinterpret_cast<clothmpc_instance*>(instance.release());
}

// Creates the base model and the effects of `entry` ("effects" present).
std::unique_ptr<EffectStack> MakeStack(const loader::Registry& registry, const json& entry,
                                       const json& context, const clothmpc_host_api* host,
                                       std::vector<EffectSummary>* summary) {
  json model_entry = entry;
  const json list = model_entry["effects"];
  model_entry.erase("effects");
  std::unique_ptr<loader::ModelComponent> base;
  try {
    base = loader::Create<loader::ModelComponent>(registry, CLOTHMPC_KIND_MODEL, model_entry,
                                                  context, host);
  } catch (const InputError& e) {
    throw ModelEntryError("/plugin", config::ValueText(entry.value("plugin", json())), e.what());
  }
  // The effects' context: the model's (sdk::Context) plus the model's mesh and step.
  json effect_context = context;
  effect_context["n_rows"] = base->n_rows();
  effect_context["n_cols"] = base->n_cols();
  if (base->info().ts_s > 0) effect_context["ts_s"] = base->info().ts_s;
  if (!effect_context.contains("cloth_mass_kg")) effect_context["cloth_mass_kg"] = 0.0;
  effect_context["model"] = base->name();
  std::vector<std::unique_ptr<loader::EffectComponent>> effects;
  std::vector<std::string> prefixes;
  std::map<std::string, int> seen;
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string at = "/effects/" + std::to_string(i) + "/plugin";
    const json& fx = list[i];
    const json plugin = fx.is_object() ? fx.value("plugin", json()) : json();
    if (!plugin.is_string()) {
      throw ModelEntryError(at, config::ValueText(plugin),
                            "expected a plug-in name \"effect/<name>\"");
    }
    try {
      json c = effect_context;
      c["seed"] = context.value("seed", uint64_t{0}) * 1000003ull + 101ull + i;
      effects.push_back(
          loader::Create<loader::EffectComponent>(registry, CLOTHMPC_KIND_EFFECT, fx, c));
    } catch (const std::exception& e) {
      throw ModelEntryError(at, config::ValueText(plugin), e.what());
    }
    const loader::EffectComponent& made = *effects.back();
    if (made.Has(CLOTHMPC_EFFECT_MASS) && !base->TakesNodeMass()) {
      throw ModelEntryError(at, config::ValueText(plugin),
                            made.name() + " adds point masses with their inertia, which " + base->name() +
                                " cannot take (it has no set_node_mass); expected a model with node masses, e.g. "
                                "model/fem_som or model/bullet_som");
    }
    if ((made.info().hooks & ~kKnownHooks) != 0 || made.info().num_params < 0) {
      throw ModelEntryError(at, config::ValueText(plugin),
                            made.name() + ": get_info reports hooks " +
                                std::to_string(made.info().hooks) + " and " +
                                std::to_string(made.info().num_params) +
                                " parameters; expected CLOTHMPC_EFFECT_* bits (at most 15) and "
                                ">= 0 parameters");
    }
    // Parameter prefix: the effect's short name; a repeated effect gets _2, _3, ...
    std::string prefix = made.name().substr(made.name().find('/') + 1);
    const int count = ++seen[prefix];
    if (count > 1) prefix += "_" + std::to_string(count);
    prefixes.push_back(prefix);
    if (summary != nullptr) summary->push_back({static_cast<int>(i), made.name(), made.info().hooks});
  }
  return std::make_unique<EffectStack>(std::move(base), std::move(effects), prefixes);
}

bool HasEffects(const json& entry) { return entry.is_object() && entry.contains("effects"); }

}  // namespace

std::unique_ptr<loader::ModelComponent> CreateModelComponent(const loader::Registry& registry,
                                                             const json& entry,
                                                             const json& context,
                                                             const clothmpc_host_api* host,
                                                             std::vector<EffectSummary>* effects) {
  if (!HasEffects(entry)) {
    try {
      return loader::Create<loader::ModelComponent>(registry, CLOTHMPC_KIND_MODEL, entry, context,
                                                    host);
    } catch (const InputError& e) {
      throw ModelEntryError("/plugin", config::ValueText(entry.value("plugin", json())), e.what());
    }
  }
  std::unique_ptr<EffectStack> stack = MakeStack(registry, entry, context, host, effects);
  // A plug-in record of its own: the base's, with the host's vtable and the composite name.
  auto plugin = std::make_shared<loader::Plugin>(
      *registry.Find(CLOTHMPC_KIND_MODEL, entry["plugin"].get<std::string>()));
  plugin->name = stack->name();
  plugin->descriptor = nullptr;
  clothmpc_instance* instance = MakeInstance(std::move(stack), &plugin->vtable);
  return std::make_unique<loader::ModelComponent>(std::move(plugin), instance);
}

void CreateModelInstance(const loader::Registry& registry, const json& entry, const json& context,
                         const clothmpc_host_api* host, const void** vtable,
                         clothmpc_instance** instance) {
  *instance = MakeInstance(MakeStack(registry, entry, context, host, nullptr), vtable);
}

}  // namespace clothmpc::runner
