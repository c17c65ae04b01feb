// A model entry with "effects" (docs/models.md "Effects"): the host creates the model from the entry
// without the key, creates each effect plug-in, and wraps them in a model of its own, a
// clothmpc_model_vtable implemented by the host. Every consumer of models (the loader's
// ModelComponent for /som, /com, replay and learning, and plug-ins that create a nested model
// through clothmpc_host_api, such as the B-SOM's backup model) sees an ordinary model; one
// step of it is
//   u' = the effects' transform_grasp in order,  F = host force + Σ effect forces,
//   the model steps with u' and F,               x' = the effects' transform_output in order,
// and its parameters are the model's followed by "<effect>.<param>" of each effect.
// Without "effects" nothing is wrapped.
#ifndef CLOTHMPC_RUNNER_EFFECT_MODEL_H_
#define CLOTHMPC_RUNNER_EFFECT_MODEL_H_

#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "clothmpc/common/error.h"
#include "clothmpc/loader/components.h"
#include "clothmpc/loader/registry.h"

namespace clothmpc::runner {

/// A model entry that could not be created, with the JSON pointer inside the entry that names
/// the culprit ("/plugin" for the model, "/effects/1/plugin" for an effect) and its value.
class ModelEntryError : public InputError {
 public:
  ModelEntryError(std::string pointer, std::string value, const std::string& message)
      : InputError(message), pointer_(std::move(pointer)), value_(std::move(value)) {}
  const std::string& pointer() const { return pointer_; }
  const std::string& value() const { return value_; }

 private:
  std::string pointer_, value_;
};

/// One effect of a wrapped model, for the host's own checks (e.g. the COM must stay linear).
struct EffectSummary {
  int index = 0;      ///< position in the entry's "effects"
  std::string name;   ///< "effect/<name>"
  uint32_t hooks = 0; ///< CLOTHMPC_EFFECT_* bits
};

/// Creates the model of `entry` ({"plugin": "model/...", ..., "effects": [...]}); the effects
/// get `context` plus the model's n_rows, n_cols and ts_s. Fills `effects` when given.
/// @throws ModelEntryError when the model or an effect fails to create.
std::unique_ptr<loader::ModelComponent> CreateModelComponent(
    const loader::Registry& registry, const nlohmann::json& entry, const nlohmann::json& context,
    const clothmpc_host_api* host = nullptr, std::vector<EffectSummary>* effects = nullptr);

/// The wrapped model of an entry WITH "effects" as a raw instance and its vtable, for
/// clothmpc_host_api::create_component (e.g. the B-SOM's backup model); the instance is
/// destroyed through `*vtable`. @pre entry holds "effects". @throws ModelEntryError.
void CreateModelInstance(const loader::Registry& registry, const nlohmann::json& entry,
                         const nlohmann::json& context, const clothmpc_host_api* host,
                         const void** vtable, clothmpc_instance** instance);

}  // namespace clothmpc::runner

#endif  // CLOTHMPC_RUNNER_EFFECT_MODEL_H_
