#include "conformance.h"

#include <dlfcn.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

#include "loopback_master.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace clothmpc::conformance {
namespace {

fs::path ExecutableDir() {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path(".") : self.parent_path();
}

std::vector<fs::path> SearchPath() {
  std::vector<fs::path> out;
  if (const char* env = std::getenv("CLOTHMPC_CONFORMANCE_PLUGINS"); env != nullptr && *env) {
    std::istringstream parts(env);
    for (std::string p; std::getline(parts, p, ':');) {
      if (!p.empty()) out.emplace_back(p);
    }
    return out;
  }
  const fs::path installed = ExecutableDir() / ".." / "lib" / "clothmpc" / "plugins";
  if (fs::is_directory(installed)) return {installed};
  return {fs::path(CLOTHMPC_CONFORMANCE_BUILD_PLUGIN_DIR)};
}

bool IsPluginFile(const fs::path& p) {
  const std::string f = p.filename().string();
  return f.rfind("libclothmpc_", 0) == 0 && p.extension() == ".so";
}

struct Registry {
  std::vector<Plugin> plugins;
  std::vector<std::string> failures;
};

const Registry& Loaded() {
  static const Registry registry = [] {
    Registry r;
    std::vector<fs::path> files;
    for (const fs::path& entry : SearchPath()) {
      if (fs::is_directory(entry)) {
        for (const auto& f : fs::directory_iterator(entry)) {
          if (IsPluginFile(f.path())) files.push_back(f.path());
        }
      } else if (fs::is_regular_file(entry)) {
        files.push_back(entry);
      } else {
        r.failures.push_back(entry.string() + ": no such file or folder");
      }
    }
    std::sort(files.begin(), files.end());
    for (const fs::path& f : files) {
      void* handle = dlopen(f.c_str(), RTLD_NOW | RTLD_LOCAL);
      if (handle == nullptr) {
        r.failures.push_back(f.string() + ": dlopen: " + dlerror());
        continue;
      }
      void* symbol = dlsym(handle, CLOTHMPC_ENTRY_SYMBOL);
      if (symbol == nullptr) {
        r.failures.push_back(f.string() + ": no symbol " CLOTHMPC_ENTRY_SYMBOL);
        continue;
      }
      const auto* d = reinterpret_cast<clothmpc_plugin_entry_fn>(symbol)();
      if (d == nullptr || d->name == nullptr) {
        r.failures.push_back(f.string() + ": " CLOTHMPC_ENTRY_SYMBOL " returned no descriptor");
        continue;
      }
      r.plugins.push_back({f.string(), d->name, d->kind, d});
    }
    std::sort(r.plugins.begin(), r.plugins.end(),
              [](const Plugin& a, const Plugin& b) { return a.name < b.name; });
    return r;
  }();
  return registry;
}

json ReadJsonFile(const fs::path& p) {
  std::ifstream in(p);
  if (!in) throw std::runtime_error(p.string() + ": cannot read");
  return json::parse(in);
}

// The records of entries.json by plug-in name: {"entry": {...}, "environment": [...]}.
const json& Records() {
  static const json records = [] {
    json r = json::object();
    std::vector<fs::path> files;
    const fs::path installed = ExecutableDir() / ".." / "share" / "clothmpc" / "conformance" /
                               "entries.json";
    files.push_back(fs::is_regular_file(installed) ? installed
                                                   : fs::path(CLOTHMPC_CONFORMANCE_ENTRIES_FILE));
    if (const char* env = std::getenv("CLOTHMPC_CONFORMANCE_ENTRIES"); env != nullptr && *env) {
      files.emplace_back(env);
    }
    for (const fs::path& f : files) {
      const json file = ReadJsonFile(f);  // kept: items() only refers to it
      for (const auto& [name, record] : file.at("plugins").items()) r[name] = record;
    }
    return r;
  }();
  return records;
}

json Defaults(const json& schema) {
  json out = json::object();
  if (!schema.is_object() || !schema.contains("properties")) return out;
  for (const auto& [key, property] : schema["properties"].items()) {
    if (property.is_object() && property.contains("default")) out[key] = property["default"];
  }
  return out;
}

json EntryFor(const std::string& name, const std::string& schema_text, const json& given) {
  json entry = Defaults(json::parse(schema_text.empty() ? "{}" : schema_text));
  if (Records().contains(name) && Records()[name].contains("entry")) {
    entry.merge_patch(Records()[name]["entry"]);
  }
  entry.merge_patch(given);
  entry["plugin"] = name;
  return entry;
}

const Plugin* FindPlugin(int kind, const std::string& name) {
  for (const Plugin& p : Discovered()) {
    if (p.kind == kind && p.name == name) return &p;
  }
  return nullptr;
}

void WriteMessage(clothmpc_error* error, const std::string& why) {
  if (error == nullptr || error->message == nullptr || error->capacity == 0) return;
  const size_t n = std::min<size_t>(why.size(), error->capacity - 1);
  std::memcpy(error->message, why.data(), n);
  error->message[n] = '\0';
}

clothmpc_status CreateComponent(void*, int32_t kind, const char* entry_json, const void** vtable,
                                clothmpc_instance** instance, clothmpc_error* error) {
  try {
    const json given = json::parse(entry_json ? entry_json : "{}");
    const std::string name = given.at("plugin").get<std::string>();
    const Plugin* p = FindPlugin(kind, name);
    if (p == nullptr) {
      WriteMessage(error, "conformance host: no " + std::string(KindName(kind)) + " plug-in " +
                              name + " on the conformance path");
      return CLOTHMPC_ERROR;
    }
    const std::string entry = EntryFor(name, p->descriptor->params_schema_json
                                                 ? p->descriptor->params_schema_json
                                                 : "",
                                       given)
                                  .dump();
    const std::string context = Context(*p, "nested").dump();
    const auto* header = static_cast<const clothmpc_vtable_header*>(p->descriptor->vtable);
    clothmpc_instance* made = header->create(entry.c_str(), context.c_str(), HostApi(), error);
    if (made == nullptr) return CLOTHMPC_ERROR;
    *instance = made;
    *vtable = p->descriptor->vtable;
    return CLOTHMPC_OK;
  } catch (const std::exception& e) {
    WriteMessage(error, std::string("conformance host: ") + e.what());
    return CLOTHMPC_ERROR;
  }
}

void DestroyComponent(void*, const void* vtable, clothmpc_instance* instance) {
  if (vtable != nullptr && instance != nullptr) {
    static_cast<const clothmpc_vtable_header*>(vtable)->destroy(instance);
  }
}

}  // namespace

const std::vector<Plugin>& Discovered() { return Loaded().plugins; }
const std::vector<std::string>& LoadFailures() { return Loaded().failures; }

std::vector<Plugin> OfKind(int kind) {
  std::vector<Plugin> out;
  for (const Plugin& p : Discovered()) {
    if (p.kind == kind) out.push_back(p);
  }
  return out;
}

std::string TestName(const Plugin& p) {
  std::string out;
  for (char c : p.name) out += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
  return out;
}

const char* KindName(int kind) {
  switch (kind) {
    case CLOTHMPC_KIND_MODEL: return "model";
    case CLOTHMPC_KIND_SOLVER: return "solver";
    case CLOTHMPC_KIND_OBSERVER: return "observer";
    case CLOTHMPC_KIND_ROBOT: return "robot";
    case CLOTHMPC_KIND_SENSOR: return "sensor";
    case CLOTHMPC_KIND_EFFECT: return "effect";
    default: return "unknown";
  }
}

json Entry(const Plugin& p) {
  return EntryFor(p.name, p.descriptor->params_schema_json ? p.descriptor->params_schema_json : "",
                  json::object());
}

json Context(const Plugin& p, const std::string& role, uint64_t seed) {
  const char* data = std::getenv("CLOTHMPC_DATA");
  json c = {{"ts_s", 0.02},        {"seed", seed},          {"role", role},
            {"data_dir", data ? data : ""}, {"config_dir", "."}, {"cloth_width_m", 0.3}};
  if (p.kind == CLOTHMPC_KIND_EFFECT) {
    // The context the host's effect wrapper gives: the model's mesh and the cloth.
    c["n_rows"] = 5;
    c["n_cols"] = 5;
    c["cloth_mass_kg"] = 0.018;
    c["model"] = "model/linear_com";
  }
  return c;
}

const clothmpc_host_api* HostApi() {
  static const clothmpc_host_api api = {sizeof(clothmpc_host_api), nullptr, &CreateComponent,
                                        &DestroyComponent};
  return &api;
}

std::string PrepareEnvironment(const Plugin& p) {
  if (!Records().contains(p.name)) return "";
  const json needs = Records()[p.name].value("environment", json::array());
  for (const json& need : needs) {
    if (need == "ros_master") {
      static std::unique_ptr<clothmpc::testing::LoopbackMaster> master;
      static std::string started;
      if (!master) {
        master = std::make_unique<clothmpc::testing::LoopbackMaster>("conformance");
        started = master->Start();
      }
      if (!started.empty()) return "a ROS master for " + p.name + ": " + started;
    } else {
      return p.name + ": unknown environment \"" + need.dump() + "\" in entries.json";
    }
  }
  return "";
}

json Record(const Plugin& p) { return Records().contains(p.name) ? Records()[p.name] : json::object(); }

double Limit(const Plugin& p, const std::string& key, double fallback) {
  if (!Records().contains(p.name) || !Records()[p.name].contains("limits")) return fallback;
  return Records()[p.name]["limits"].value(key, fallback);
}

std::string Partner(const Plugin& p) {
  return Records().contains(p.name) ? Records()[p.name].value("partner", "") : "";
}

Instance::Instance(const Plugin& p, const json& entry, const json& context) : plugin_(p) {
  const std::string e = entry.dump(), c = context.dump();
  const auto* header = static_cast<const clothmpc_vtable_header*>(p.descriptor->vtable);
  self_ = header->create(e.c_str(), c.c_str(), HostApi(), error());
}

Instance::~Instance() {
  if (self_ != nullptr) {
    static_cast<const clothmpc_vtable_header*>(plugin_.descriptor->vtable)->destroy(self_);
  }
}

std::vector<double> FlatHangingState(int n_rows, int n_cols, double width_m) {
  const int n = n_rows * n_cols;
  const double height = width_m * (n_rows - 1) / std::max(1, n_cols - 1);
  std::vector<double> x(6 * static_cast<size_t>(n), 0.0);
  for (int r = 0; r < n_rows; ++r) {
    for (int c = 0; c < n_cols; ++c) {
      const int k = r * n_cols + c;
      x[k] = -width_m / 2 + c * width_m / (n_cols - 1);
      x[n + k] = -0.4;
      x[2 * n + k] = 0.35 - height + r * height / (n_rows - 1);
    }
  }
  return x;
}

clothmpc_grasp GraspOf(const std::vector<double>& state, int n_rows, int n_cols) {
  const int n = n_rows * n_cols, left = n - n_cols, right = n - 1;
  clothmpc_grasp g{};
  g.struct_size = sizeof(g);
  for (int a = 0; a < 3; ++a) {
    g.left_W[a] = state[static_cast<size_t>(a * n + left)];
    g.right_W[a] = state[static_cast<size_t>(a * n + right)];
  }
  return g;
}

}  // namespace clothmpc::conformance
