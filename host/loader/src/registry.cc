#include "clothmpc/loader/registry.h"

#include <dlfcn.h>
#include <elf.h>
#include <unistd.h>

#include <algorithm>
#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

#include "clothmpc/common/error.h"
#include "clothmpc/common/input_file.h"
#include "clothmpc/sdk/compat.h"

namespace clothmpc::loader {
namespace fs = std::filesystem;

namespace {

constexpr const char* kKindNames[] = {"", "model", "solver", "observer", "robot", "sensor",
                                      "effect"};

// dlopen maps a shared library's segments as the ELF header lays them out; a file cut short
// (a copy interrupted, a full disk during an install) maps pages past its end, and touching
// them kills the process with SIGBUS. Check that every segment lies inside the file first.
// Returns an empty string when the file is whole (or not ELF: dlopen then says why).
std::string TruncatedElf(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  Elf64_Ehdr eh{};
  if (!in.read(reinterpret_cast<char*>(&eh), sizeof eh) || std::memcmp(eh.e_ident, ELFMAG, SELFMAG) != 0 ||
      eh.e_ident[EI_CLASS] != ELFCLASS64) {
    return "";
  }
  std::error_code ec;
  const uint64_t size = fs::file_size(file, ec);
  if (ec) return "";
  auto beyond = [&](uint64_t offset, uint64_t length) { return offset > size || length > size - offset; };
  if (beyond(eh.e_phoff, uint64_t{eh.e_phnum} * eh.e_phentsize) ||
      beyond(eh.e_shoff, uint64_t{eh.e_shnum} * eh.e_shentsize)) {
    return "its headers lie beyond the end of the file (" + std::to_string(size) + " bytes)";
  }
  for (int i = 0; i < eh.e_phnum; ++i) {
    Elf64_Phdr ph{};
    in.seekg(static_cast<std::streamoff>(eh.e_phoff + uint64_t{static_cast<unsigned>(i)} * eh.e_phentsize));
    if (!in.read(reinterpret_cast<char*>(&ph), sizeof ph)) return "program header " + std::to_string(i) + " is cut off";
    if (ph.p_type == PT_LOAD && beyond(ph.p_offset, ph.p_filesz)) {
      return "segment " + std::to_string(i) + " needs " + std::to_string(ph.p_offset + ph.p_filesz) +
             " bytes, the file has " + std::to_string(size);
    }
  }
  return "";
}

fs::path ExecutableDir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::current_path() : exe.parent_path();
}

}  // namespace

std::string KindName(int kind) {
  return kind >= 1 && kind <= 6 ? kKindNames[kind] : "";
}

int KindFromName(const std::string& name) {
  for (int k = 1; k <= 6; ++k) {
    if (name == kKindNames[k]) return k;
  }
  return 0;
}

std::shared_ptr<const Plugin> LoadPluginFile(const fs::path& named) {
  const std::string where = "plugin " + named.string() + ": ";
  try {
    CheckInputFile(named, kMaxPluginFileBytes, "a shared library (.so)");
  } catch (const InputError& e) {
    throw InputError("plugin ", e);
  }
  // dlopen searches the loader's path (LD_LIBRARY_PATH, the cache) for a name without a slash:
  // "mine.so" would never be the file in the working folder that the user named.
  std::error_code ec;
  const fs::path file = fs::absolute(named, ec).lexically_normal();
  if (const std::string cut = TruncatedElf(file); !cut.empty()) {
    throw InputError(where + "truncated shared library: " + cut + "; rebuild or reinstall it");
  }
  ::dlerror();
  void* handle = ::dlopen(file.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (handle == nullptr) {
    const char* why = ::dlerror();
    throw InputError(where + "cannot load: " + (why ? why : "unknown dlopen error"));
  }
  void* symbol = ::dlsym(handle, CLOTHMPC_ENTRY_SYMBOL);
  if (symbol == nullptr) {
    throw InputError(where + "no symbol " CLOTHMPC_ENTRY_SYMBOL
                     "; not a clothmpc plug-in (build it with clothmpc_add_plugin)");
  }
  const auto entry = reinterpret_cast<clothmpc_plugin_entry_fn>(symbol);
  const clothmpc_plugin_descriptor* d = entry();
  if (d == nullptr) throw InputError(where + CLOTHMPC_ENTRY_SYMBOL " returned no descriptor");
  // ABI major first: a different major may lay the struct out differently altogether.
  if (d->abi_major != CLOTHMPC_ABI_MAJOR) {
    throw InputError(where + "ABI " + std::to_string(d->abi_major) + "." +
                     std::to_string(d->abi_minor) + ", host speaks " +
                     std::to_string(CLOTHMPC_ABI_MAJOR) + ".x; rebuild it against clothmpc SDK " +
                     std::to_string(CLOTHMPC_ABI_MAJOR) + ".");
  }
  if (d->struct_size < sdk::compat::MinimumSize<clothmpc_plugin_descriptor>()) {
    throw InputError(where + "descriptor of " + std::to_string(d->struct_size) +
                     " bytes, expected " + std::to_string(sdk::compat::MinimumSize<clothmpc_plugin_descriptor>()) +
                     "; rebuild it against clothmpc SDK " + std::to_string(CLOTHMPC_ABI_MAJOR) +
                     ".");
  }
  const std::string kind = KindName(d->kind);
  if (kind.empty()) {
    throw InputError(where + "kind " + std::to_string(d->kind) +
                     " is not a plug-in kind; expected 1..6 (model, solver, observer, robot, "
                     "sensor, effect)");
  }
  const std::string name = d->name ? d->name : "";
  if (name.rfind(kind + "/", 0) != 0 || name.size() <= kind.size() + 1) {
    throw InputError(where + "name \"" + name + "\" does not match its kind; expected \"" + kind +
                     "/<name>\"");
  }
  const auto* header = static_cast<const clothmpc_vtable_header*>(d->vtable);
  if (header == nullptr || header->create == nullptr || header->destroy == nullptr) {
    throw InputError(where + kind + " vtable is missing or lacks create/destroy");
  }
  // The compatibility rule (core/sdk compat.h): refused only when the vtable ends before an
  // entry every plug-in of its kind must have; optional entries past its end are asked for
  // one by one (CLOTHMPC_HAS_ENTRY), so a vtable that grows breaks no installed plug-in.
  const sdk::compat::VtableLayout layout = sdk::compat::LayoutOf(d->kind);
  if (header->struct_size < layout.RequiredSize()) {
    throw InputError(where + kind + " vtable of " + std::to_string(header->struct_size) +
                     " bytes, expected " + std::to_string(layout.RequiredSize()) +
                     "; rebuild it against clothmpc SDK " + std::to_string(CLOTHMPC_ABI_MAJOR) + "." +
                     std::to_string(layout.RebuildMinor(header->struct_size)) + " or later");
  }
  auto plugin = std::make_shared<Plugin>();
  plugin->name = name;
  plugin->version = d->version ? d->version : "";
  plugin->summary = d->summary ? d->summary : "";
  plugin->file = file;
  plugin->kind = d->kind;
  plugin->abi_major = d->abi_major;
  plugin->abi_minor = d->abi_minor;
  plugin->descriptor = d;
  plugin->vtable = d->vtable;
  try {
    plugin->schema = nlohmann::json::parse(d->params_schema_json ? d->params_schema_json : "{}");
  } catch (const nlohmann::json::exception& e) {
    throw InputError(where + "parameter schema is not valid JSON: " + e.what());
  }
  if (!plugin->schema.is_object()) throw InputError(where + "parameter schema is not an object");
  if (!plugin->schema.contains("type")) plugin->schema["type"] = "object";
  return plugin;
}

std::vector<fs::path> SearchPath(const std::vector<fs::path>& extra) {
  std::vector<fs::path> path;
  const fs::path exe_dir = ExecutableDir();
  path.push_back((exe_dir / ".." / "lib" / "clothmpc" / "plugins").lexically_normal());
  if (const char* env = std::getenv("CLOTHMPC_PLUGIN_PATH"); env != nullptr) {
    std::stringstream in(env);
    std::string item;
    while (std::getline(in, item, ':')) {
      if (!item.empty()) path.emplace_back(item);
    }
  }
  path.insert(path.end(), extra.begin(), extra.end());
  return path;
}

void Registry::Scan(const std::vector<fs::path>& folders) {
  for (const fs::path& folder : folders) {
    std::error_code ec;
    if (!fs::is_directory(folder, ec)) continue;
    std::vector<fs::path> files;
    for (const auto& entry : fs::directory_iterator(folder, ec)) {
      const std::string f = entry.path().filename().string();
      if (f.rfind("libclothmpc_", 0) == 0 && entry.path().extension() == ".so") {
        files.push_back(entry.path());
      }
    }
    std::sort(files.begin(), files.end());
    for (const fs::path& f : files) {
      try {
        Add(LoadPluginFile(f));
      } catch (const InputError& e) {
        failures_[f.string()] = e.what();
      }
    }
  }
}

void Registry::Add(std::shared_ptr<const Plugin> plugin) {
  if (Find(plugin->kind, plugin->name) != nullptr) {
    shadowed_.push_back(plugin->file.string() + " (" + plugin->name + ")");
    return;
  }
  plugins_.push_back(std::move(plugin));
}

const Plugin* Registry::Find(int kind, const std::string& name) const {
  for (const auto& p : plugins_) {
    if (p->kind == kind && p->name == name) return p.get();
  }
  return nullptr;
}

std::string Registry::KnownText(int kind) const {
  std::vector<std::string> names;
  for (const auto& p : plugins_) {
    if (p->kind == kind) names.push_back(p->name);
  }
  std::sort(names.begin(), names.end());
  std::string s = "known " + KindName(kind) + "s: ";
  if (names.empty()) s += "(none found on the plug-in search path)";
  for (size_t i = 0; i < names.size(); ++i) s += (i ? ", " : "") + names[i];
  if (!failures_.empty()) {
    s += " (" + std::to_string(failures_.size()) +
         " file(s) failed to load; see `clothmpc plugins`)";
  }
  return s;
}

const Plugin& Registry::Get(int kind, const std::string& name) const {
  const Plugin* p = Find(kind, name);
  if (p == nullptr) {
    throw InputError("\"" + name + "\" is not a known plug-in; " + KnownText(kind) + ".");
  }
  return *p;
}

}  // namespace clothmpc::loader
