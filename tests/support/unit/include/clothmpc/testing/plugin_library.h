// Test-only: a built plug-in library opened as the host opens it (dlopen, the entry symbol),
// for the tests of a plug-in's C vtable.
#ifndef CLOTHMPC_TESTING_PLUGIN_LIBRARY_H_
#define CLOTHMPC_TESTING_PLUGIN_LIBRARY_H_

#include <dlfcn.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "clothmpc/sdk/abi.h"

namespace clothmpc::testing {

/// The descriptor of the plug-in library at `path`. The library stays loaded: the host never
/// relies on dlclose (style.md, "The boundary"). nullptr, with a test failure saying why, when
/// it does not load or has no entry.
inline const clothmpc_plugin_descriptor* OpenPlugin(const char* path) {
  void* handle = dlopen(path, RTLD_NOW | RTLD_LOCAL);
  if (handle == nullptr) {
    ADD_FAILURE() << dlerror();
    return nullptr;
  }
  const auto entry =
      reinterpret_cast<clothmpc_plugin_entry_fn>(dlsym(handle, CLOTHMPC_ENTRY_SYMBOL));
  if (entry == nullptr) {
    ADD_FAILURE() << path << ": " << dlerror();
    return nullptr;
  }
  const clothmpc_plugin_descriptor* descriptor = entry();
  if (descriptor == nullptr) ADD_FAILURE() << path << ": the entry returned no descriptor";
  return descriptor;
}

/// The fixture every test of one plug-in's C vtable starts from: the library opened as the
/// host opens it, its vtable of kind `Vtable` (clothmpc_model_vtable, ...), and the error
/// buffer the calls write into. `Base` is the fixture it extends (::testing::Test, or one that
/// first checks the data pack).
template <class Vtable, class Base = ::testing::Test>
class PluginVtableTest : public Base {
 protected:
  /// Opens the library at `path`; from SetUp, which returns when it failed
  /// (`if (this->HasFatalFailure()) return;`).
  void OpenVtable(const char* path) {
    descriptor_ = OpenPlugin(path);
    ASSERT_NE(descriptor_, nullptr);
    vtable_ = static_cast<const Vtable*>(descriptor_->vtable);
  }

  /// An instance of the entry `config` in the host's `context`; null on failure, with the
  /// message in error_text_.
  clothmpc_instance* Create(const nlohmann::json& config, const nlohmann::json& context) {
    error_text_[0] = '\0';
    return vtable_->create(config.dump().c_str(), context.dump().c_str(), nullptr, &error_);
  }

  /// The instance's `Info` (clothmpc_model_info, clothmpc_sensor_info, ...), offered with the
  /// whole struct's room; a test failure when get_info fails.
  template <class Info>
  Info GetInfo(clothmpc_instance* self) {
    Info info{};
    info.struct_size = sizeof(info);
    EXPECT_EQ(vtable_->get_info(self, &info, &error_), CLOTHMPC_OK) << error_text_;
    return info;
  }

  const clothmpc_plugin_descriptor* descriptor_ = nullptr;
  const Vtable* vtable_ = nullptr;
  char error_text_[2048] = {};
  clothmpc_error error_{error_text_, sizeof(error_text_)};
};

}  // namespace clothmpc::testing

#endif  // CLOTHMPC_TESTING_PLUGIN_LIBRARY_H_
