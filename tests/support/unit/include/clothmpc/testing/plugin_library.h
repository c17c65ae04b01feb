// Test-only: a built plug-in library opened as the host opens it (dlopen, the entry symbol),
// for the tests of a plug-in's C vtable.
#ifndef CLOTHMPC_TESTING_PLUGIN_LIBRARY_H_
#define CLOTHMPC_TESTING_PLUGIN_LIBRARY_H_

#include <dlfcn.h>

#include <gtest/gtest.h>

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

}  // namespace clothmpc::testing

#endif  // CLOTHMPC_TESTING_PLUGIN_LIBRARY_H_
