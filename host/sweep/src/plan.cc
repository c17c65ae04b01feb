#include "clothmpc/sweep/plan.h"

#include <cstdio>
#include <map>
#include <sstream>
#include <system_error>
#include <tuple>
#include <utility>

#include "clothmpc/common/error.h"
#include "clothmpc/common/paths.h"
#include "clothmpc/config/config.h"
#include "clothmpc/loader/registry.h"
#include "clothmpc/reference/trajectory.h"
#include "clothmpc/runner/experiment.h"
#include "io.h"

namespace clothmpc::sweep {

uint64_t Fnv1a64(std::string_view bytes, uint64_t h) {
  for (const char c : bytes) {
    h ^= static_cast<unsigned char>(c);
    h *= 1099511628211ull;
  }
  return h;
}

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using Pairs = std::vector<std::pair<std::string, std::string>>;

bool EndsWithFile(const std::string& s) { return s.size() > 5 && s.compare(s.size() - 5, 5, "_file") == 0; }

// Values at these pointers are file or folder paths: made absolute so that the resolved
// config runs from its run folder, and (files) hashed by content.
bool IsPathPointer(const std::string& p) {
  if (p == "/reference/trajectory" || p.rfind("/plugin_path/", 0) == 0) return true;
  return EndsWithFile(p.substr(p.rfind('/') + 1));
}

std::string Child(const std::string& pointer, const std::string& key) {
  return pointer + "/" + config::EscapeToken(key);
}

// Makes relative path strings inside `value` (set at `pointer`) absolute against `dir`.
void AbsolutizeUnder(json& value, const std::string& pointer, const fs::path& dir) {
  if (value.is_object()) {
    for (auto it = value.begin(); it != value.end(); ++it) AbsolutizeUnder(it.value(), Child(pointer, it.key()), dir);
  } else if (value.is_array()) {
    for (size_t i = 0; i < value.size(); ++i) AbsolutizeUnder(value[i], pointer + "/" + std::to_string(i), dir);
  } else if (value.is_string() && IsPathPointer(pointer)) {
    const fs::path p = value.get<std::string>();
    if (!p.empty() && p.is_relative()) value = (dir / p).lexically_normal().string();
  }
}

// Makes the remaining relative paths of a validated document absolute, the way `clothmpc run`
// would resolve them: *_file against the top-level config's folder (plug-ins get it as
// config_dir), the others against the file that set them.
void AbsolutizeDocument(json& value, const std::string& pointer, const config::Document& doc) {
  if (value.is_object()) {
    for (auto it = value.begin(); it != value.end(); ++it) {
      AbsolutizeDocument(it.value(), Child(pointer, it.key()), doc);
    }
  } else if (value.is_array()) {
    for (size_t i = 0; i < value.size(); ++i) AbsolutizeDocument(value[i], pointer + "/" + std::to_string(i), doc);
  } else if (value.is_string() && IsPathPointer(pointer)) {
    const fs::path p = value.get<std::string>();
    if (p.empty() || p.is_absolute()) return;
    const fs::path dir =
        EndsWithFile(pointer) ? fs::absolute(doc.path).parent_path() : fs::absolute(doc.DirOf(pointer));
    value = (dir / p).lexically_normal().string();
  }
}

void CollectPlugins(const json& v, const std::string& pointer, Pairs& out) {
  if (v.is_object()) {
    if (v.contains("plugin") && v["plugin"].is_string()) out.emplace_back(pointer, v["plugin"].get<std::string>());
    for (auto it = v.begin(); it != v.end(); ++it) CollectPlugins(it.value(), Child(pointer, it.key()), out);
  } else if (v.is_array()) {
    for (size_t i = 0; i < v.size(); ++i) CollectPlugins(v[i], pointer + "/" + std::to_string(i), out);
  }
}

void CollectFiles(const json& v, const std::string& pointer, Pairs& out) {
  if (v.is_object()) {
    for (auto it = v.begin(); it != v.end(); ++it) CollectFiles(it.value(), Child(pointer, it.key()), out);
  } else if (v.is_array()) {
    for (size_t i = 0; i < v.size(); ++i) CollectFiles(v[i], pointer + "/" + std::to_string(i), out);
  } else if (v.is_string() && IsPathPointer(pointer) && pointer.rfind("/plugin_path/", 0) != 0 &&
             !v.get<std::string>().empty()) {
    out.emplace_back(pointer, v.get<std::string>());
  }
}

std::string Hex16(uint64_t h) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

// The run hash: FNV-1a 64 over the resolved config (compact JSON, keys sorted, paths
// absolute), each plug-in entry's name and the version found in the registry, and the bytes
// of every data file the config names (a numbered trajectory: its resolved rows).
// Throws a message (without the matrix prefix) for a missing data file.
std::string RunHash(const json& config, const loader::Registry& registry) {
  uint64_t h = Fnv1a64("clothmpc-sweep-run/1\nconfig ");
  h = Fnv1a64(config.dump(), h);
  Pairs plugins;
  CollectPlugins(config, "", plugins);
  for (const auto& [pointer, name] : plugins) {
    const loader::Plugin* p = registry.Find(loader::KindFromName(name.substr(0, name.find('/'))), name);
    h = Fnv1a64("\nplugin " + pointer + " " + name + " " + (p ? p->version : std::string("?")), h);
  }
  Pairs files;
  CollectFiles(config, "", files);
  for (const auto& [pointer, path] : files) {
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) {
      throw InputError(pointer + " = " + config::ValueText(json(path)) + "; no such file");
    }
    h = Fnv1a64("\nfile " + pointer + " ", h);
    h = Fnv1a64(ReadText(path), h);
  }
  const json& traj = config["reference"]["trajectory"];
  if (traj.is_number_integer()) {
    const reference::Trajectory t = reference::ResolveNumbered(
        traj.get<int>(), config["reference"].value("source", "auto"), ProjectDir(), DataDir());
    h = Fnv1a64("\ntrajectory " + t.name + " ", h);
    for (const reference::Row& r : t.rows) {
      h = Fnv1a64(std::string_view(reinterpret_cast<const char*>(r.data()), sizeof(double) * 6), h);
    }
  }
  return Hex16(h);
}

std::string SetText(const std::string& pointer, const json& value) { return pointer + "=" + value.dump(); }

std::string RunOf(const Run& r, int total) {
  return "(run " + std::to_string(r.index + 1) + " of " + std::to_string(total) + ")";
}

// Prefixes each line of a config error with where in the matrix the point comes from; an
// error on a value an axis set names that axis value.
std::vector<std::string> PointError(const Matrix& m, const Run& r, int total, const InputError& e) {
  std::vector<std::string> out;
  for (const std::string& line : e.issues()) {
    std::string where = "/axes";
    std::string body = line;
    if (body.rfind("--set: ", 0) == 0) body = body.substr(7);
    for (size_t i = 0; i < m.axes.size(); ++i) {
      const std::string& p = m.axes[i].pointer;
      const bool at_axis = body.compare(0, p.size(), p) == 0 &&
                           (body.size() == p.size() || body[p.size()] == ' ' || body[p.size()] == '/');
      if (at_axis) where = "/axes/" + std::to_string(i) + "/values/" + std::to_string(r.value_index[i]);
    }
    if (where == "/axes") {
      for (auto it = m.set.begin(); it != m.set.end(); ++it) {
        if (body.compare(0, it.key().size(), it.key()) == 0) where = "/set/" + config::EscapeToken(it.key());
      }
    }
    if (where == "/axes" && body.rfind("/seed ", 0) == 0 && m.repetitions > 1) where = "/seed0";
    out.push_back(m.file.string() + ": " + where + " " + RunOf(r, total) + ": " + body);
  }
  return out;
}

// A pointer must name a value of the base config (defaults filled) or a new key in one of
// its objects (the schema then checks the key).
void CheckAxesInBase(const Matrix& m, const json& v) {
  for (size_t a = 0; a < m.axes.size(); ++a) {
    const json::json_pointer ptr(m.axes[a].pointer);
    if (v.contains(ptr) || (v.contains(ptr.parent_pointer()) && v[ptr.parent_pointer()].is_object())) continue;
    json::json_pointer parent = ptr.parent_pointer();
    while (!parent.empty() && !v.contains(parent)) parent = parent.parent_pointer();
    std::string known;
    if (v[parent].is_object()) {
      for (auto it = v[parent].begin(); it != v[parent].end(); ++it) known += (known.empty() ? "" : ", ") + it.key();
    }
    throw InputError(Issue(m, "/axes/" + std::to_string(a) + "/pointer", json(m.axes[a].pointer),
                           "not in the base config " + m.base.filename().string() + " (" +
                               (parent.empty() ? std::string("/") : parent.to_string()) + " has: " + known + ")"));
  }
}

}  // namespace

std::vector<Run> Plan(const Matrix& m) {
  // Mixed-radix enumeration over the groups, the first group outermost; repetitions innermost.
  std::vector<size_t> radix;
  size_t points = 1;
  for (const auto& g : m.groups) {
    radix.push_back(m.axes[g[0]].values.size());
    points *= radix.back();
  }
  std::vector<Run> runs;
  for (size_t p = 0; p < points; ++p) {
    std::vector<int> vi(m.axes.size(), 0);
    size_t rest = p;
    for (size_t g = m.groups.size(); g-- > 0;) {
      const int k = static_cast<int>(rest % radix[g]);
      rest /= radix[g];
      for (int a : m.groups[g]) vi[a] = k;
    }
    for (int rep = 0; rep < m.repetitions; ++rep) {
      Run r;
      r.index = static_cast<int>(runs.size());
      r.value_index = vi;
      r.repetition = rep;
      for (size_t a = 0; a < m.axes.size(); ++a) r.point[m.axes[a].pointer] = m.axes[a].values[vi[a]];
      runs.push_back(std::move(r));
    }
  }
  return runs;
}

void Resolve(const Matrix& m, std::vector<Run>& runs, const fs::path& out) {
  // The base alone first: its errors are the base file's, and its /seed is seed0's default.
  runner::ValidatedConfig base = runner::LoadAndValidate(m.base, {});
  const int64_t seed0 = m.has_seed0 ? m.seed0 : static_cast<int64_t>(runner::ParseExperimentSpec(base.doc).seed);
  // Building the runs' configs, not reading one: the axes must name keys of the base document,
  // and each run's document is written out as its config (the one place of this command that
  // handles the JSON of an experiment).
  CheckAxesInBase(m, base.doc.value);
  std::vector<std::string> common;
  for (auto it = m.set.begin(); it != m.set.end(); ++it) {
    json value = it.value();
    AbsolutizeUnder(value, it.key(), m.dir);
    common.push_back(SetText(it.key(), value));
  }
  std::map<std::string, int> seen;
  const int total = static_cast<int>(runs.size());
  for (Run& r : runs) {
    std::vector<std::string> sets = common;
    for (size_t a = 0; a < m.axes.size(); ++a) {
      json value = m.axes[a].values[r.value_index[a]];
      AbsolutizeUnder(value, m.axes[a].pointer, m.dir);
      sets.push_back(SetText(m.axes[a].pointer, value));
    }
    r.seed = seed0 + r.repetition;
    if (m.repetitions > 1 || m.has_seed0) sets.push_back(SetText("/seed", json(r.seed)));
    try {
      runner::ValidatedConfig cfg = runner::LoadAndValidate(m.base, sets);
      r.seed = static_cast<int64_t>(runner::ParseExperimentSpec(cfg.doc).seed);
      json v = cfg.doc.value;
      // `clothmpc run` injects /disturbances again when it loads run.config.json.
      runner::StripInjectedDisturbances(v);
      AbsolutizeDocument(v, "", cfg.doc);
      r.hash = RunHash(v, cfg.registry);
      r.config = std::move(v);
    } catch (const InputError& e) {
      throw InputError(PointError(m, r, total, e));
    }
    const auto [it, fresh] = seen.emplace(r.hash, r.index);
    if (!fresh) {
      throw InputError(m.file.string() + ": /axes " + RunOf(r, total) + " = " + config::ValueText(r.point) +
                       "; resolves to the same config as run " + std::to_string(it->second + 1) + " (hash " +
                       r.hash + "); every point must differ");
    }
    r.folder = out / "runs" / r.hash;
  }
}

}  // namespace clothmpc::sweep
