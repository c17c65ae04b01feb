#include "clothmpc/loader/host_services.h"

#include <algorithm>
#include <cstring>
#include <exception>
#include <stdexcept>
#include <string>
#include <utility>

namespace clothmpc::loader {

using nlohmann::json;

HostServices::HostServices(const Registry* registry, json context, EffectModelMaker with_effects)
    : registry_(registry), context_(std::move(context)), with_effects_(std::move(with_effects)) {
  api_.struct_size = sizeof(api_);
  api_.host = this;
  api_.create_component = &CreateComponent;
  api_.destroy_component = &DestroyComponent;
}

clothmpc_status HostServices::CreateComponent(void* host, int32_t kind, const char* entry_json,
                                              const void** vtable, clothmpc_instance** instance,
                                              clothmpc_error* error) {
  auto* self = static_cast<HostServices*>(host);
  auto fail = [&](const std::string& why) {
    if (error != nullptr && error->message != nullptr && error->capacity > 0) {
      const size_t n = std::min<size_t>(why.size(), error->capacity - 1);
      std::memcpy(error->message, why.data(), n);
      error->message[n] = '\0';
    }
    return CLOTHMPC_ERROR;
  };
  try {
    const json entry = json::parse(entry_json ? entry_json : "{}");
    json context = self->context_;
    context["role"] = "nested";
    if (kind == CLOTHMPC_KIND_MODEL && entry.is_object() && entry.contains("effects")) {
      // e.g. the B-SOM's backup model with effects: the host's wrapper (runner/effect_model.h).
      if (!self->with_effects_) {
        throw std::runtime_error("a nested model with \"effects\" needs the host's effect wrapper");
      }
      self->with_effects_(entry, context, self->api(), vtable, instance);
      return CLOTHMPC_OK;
    }
    const Plugin& p = self->registry_->Get(kind, entry.at("plugin").get<std::string>());
    const std::string context_text = context.dump();
    const auto* header = static_cast<const clothmpc_vtable_header*>(p.vtable);
    clothmpc_instance* made = header->create(entry_json, context_text.c_str(), self->api(), error);
    if (made == nullptr) return CLOTHMPC_ERROR;  // the plug-in wrote its message
    *instance = made;
    *vtable = p.vtable;
    return CLOTHMPC_OK;
  } catch (const std::exception& e) {
    return fail(e.what());
  }
}

void HostServices::DestroyComponent(void*, const void* vtable, clothmpc_instance* instance) {
  if (vtable != nullptr && instance != nullptr) {
    static_cast<const clothmpc_vtable_header*>(vtable)->destroy(instance);
  }
}

}  // namespace clothmpc::loader
