// What the host offers plug-ins during create (clothmpc_host_api): nested components, e.g. the
// backup model of a B-SOM observer, created from the same registry and context. The loader
// creates any entry a plug-in of the registry takes as it is; a model entry with "effects"
// needs the runner's effect wrapper, which the runner hands in (runner/effect_model.h).
#ifndef CLOTHMPC_LOADER_HOST_SERVICES_H_
#define CLOTHMPC_LOADER_HOST_SERVICES_H_

#include <functional>

#include <nlohmann/json.hpp>

#include "clothmpc/loader/registry.h"
#include "clothmpc/sdk/abi.h"

namespace clothmpc::loader {

class HostServices {
 public:
  /// Creates the model of an entry with "effects" as a raw instance and its vtable; throws
  /// on failure (the message reaches the plug-in that asked).
  using EffectModelMaker = std::function<void(
      const nlohmann::json& entry, const nlohmann::json& context, const clothmpc_host_api* api,
      const void** vtable, clothmpc_instance** instance)>;

  /// Nested components of the plug-ins of `registry` (which must outlive this), created with
  /// `context` as their context (role "nested"). Without `with_effects` a model entry with
  /// "effects" is refused.
  HostServices(const Registry* registry, nlohmann::json context,
               EffectModelMaker with_effects = nullptr);
  HostServices(const HostServices&) = delete;
  HostServices& operator=(const HostServices&) = delete;

  const clothmpc_host_api* api() const { return &api_; }

 private:
  static clothmpc_status CreateComponent(void* host, int32_t kind, const char* entry_json,
                                         const void** vtable, clothmpc_instance** instance,
                                         clothmpc_error* error);
  static void DestroyComponent(void* host, const void* vtable, clothmpc_instance* instance);
  const Registry* registry_;
  nlohmann::json context_;
  EffectModelMaker with_effects_;
  clothmpc_host_api api_{};
};

}  // namespace clothmpc::loader

#endif  // CLOTHMPC_LOADER_HOST_SERVICES_H_
