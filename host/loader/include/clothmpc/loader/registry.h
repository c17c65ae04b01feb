// Finding, loading and checking plug-ins (gz-plugin style): dlopen(RTLD_NOW | RTLD_LOCAL),
// one entry symbol, ABI major, descriptor size, kind and vtable size checked, each mismatch
// named with the file, the expected and the found value.
#ifndef CLOTHMPC_LOADER_REGISTRY_H_
#define CLOTHMPC_LOADER_REGISTRY_H_

#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "clothmpc/sdk/abi.h"

namespace clothmpc::loader {

/// "model", "solver", ... for a clothmpc_kind; "" when unknown.
std::string KindName(int kind);
/// The kind for "model", "solver", ...; 0 when unknown.
int KindFromName(const std::string& name);

/// A loaded plug-in library. Instances keep it alive; it is never dlclose'd (style.md: never
/// rely on dlclose unloading).
struct Plugin {
  std::string name;     ///< "kind/name"
  std::string version;
  std::string summary;
  std::filesystem::path file;
  int kind = 0;
  int abi_major = 0;
  int abi_minor = 0;
  nlohmann::json schema;  ///< parameters of the component entry (without "plugin")
  const clothmpc_plugin_descriptor* descriptor = nullptr;
  const void* vtable = nullptr;
};

/// Loads one file and checks it. A relative path names a file from the working folder (never
/// one on the dynamic loader's search path). @throws InputError with the pinned message for: a
/// path that is not a regular file or is larger than 1 GiB, a file that cannot be loaded, no entry symbol, a null descriptor, a descriptor of the wrong size, a
/// different ABI major, an unknown kind, a name that does not start with its kind, a vtable
/// smaller than the host's, an invalid parameter schema.
std::shared_ptr<const Plugin> LoadPluginFile(const std::filesystem::path& file);

/// The default search path: the folder next to the binary (<exe>/../lib/clothmpc/plugins),
/// then each folder of $CLOTHMPC_PLUGIN_PATH (':'-separated), then `extra` (a config's
/// plugin_path).
std::vector<std::filesystem::path> SearchPath(const std::vector<std::filesystem::path>& extra = {});

/// Every plug-in found on a search path. The first file to provide a name wins.
class Registry {
 public:
  /// Scans the folders for libclothmpc_*.so. Files that fail to load are remembered in
  /// `failures()`, not thrown, so that one broken file does not hide the others.
  void Scan(const std::vector<std::filesystem::path>& folders);
  /// Adds one plug-in (tests, explicit files). Replaces nothing already known.
  void Add(std::shared_ptr<const Plugin> plugin);

  /// @throws InputError "`name` is not a known plug-in; known <kind>s: a, b" when absent.
  const Plugin& Get(int kind, const std::string& name) const;
  const Plugin* Find(int kind, const std::string& name) const;
  /// Text listing the known plug-ins of a kind, for error messages.
  std::string KnownText(int kind) const;

  const std::vector<std::shared_ptr<const Plugin>>& plugins() const { return plugins_; }
  /// file -> message of every file that failed to load during Scan.
  const std::map<std::string, std::string>& failures() const { return failures_; }
  /// Later files that provided an already-known name (shadowed).
  const std::vector<std::string>& shadowed() const { return shadowed_; }

 private:
  std::vector<std::shared_ptr<const Plugin>> plugins_;
  std::map<std::string, std::string> failures_;
  std::vector<std::string> shadowed_;
};

}  // namespace clothmpc::loader

#endif  // CLOTHMPC_LOADER_REGISTRY_H_
