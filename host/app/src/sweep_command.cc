// `clothmpc sweep`: the matrix format (clothmpc-sweep/1), its validation, the run hash, the
// process pool (fork/exec of this binary), failure records, resume and results.csv.
#include "sweep_command.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "clothmpc/common/atomic_file.h"
#include "clothmpc/common/error.h"
#include "clothmpc/common/paths.h"
#include "clothmpc/config/config.h"
#include "clothmpc/loader/registry.h"
#include "clothmpc/reference/trajectory.h"
#include "clothmpc/runner/experiment.h"

namespace clothmpc::app {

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
using Clock = std::chrono::steady_clock;

constexpr const char* kFormat = "clothmpc-sweep/1";

const char* kSweepHelp =
    "usage: clothmpc sweep MATRIX.json [-j N] [--resume] [--out DIR] [--time-limit-s S] [--dry-run]\n"
    "\n"
    "Runs every point of a matrix file (format clothmpc-sweep/1):\n"
    "  {\"format\": \"clothmpc-sweep/1\", \"name\": \"hp\", \"base\": \"../sim_lin.json\",\n"
    "   \"set\": {\"/reference/extra_hold_s\": 0},             (optional, every run)\n"
    "   \"axes\": [{\"pointer\": \"/controller/ts_s\", \"values\": [0.01, 0.02]},\n"
    "            {\"pointer\": \"/solver\", \"values\": [{\"plugin\": \"solver/sqp\"}, ...]}],\n"
    "   \"zip\": [[\"/a\", \"/b\"]],   (optional: these axes advance together; groups are crossed)\n"
    "   \"repetitions\": 1, \"seed0\": 0,   (optional: N runs per point, /seed = seed0 + i)\n"
    "   \"plot\": {\"figure\": \"...\"}}   (optional: read by clothmpc plot, not by the sweep)\n"
    "base and relative paths in values (trajectory files, plugin_path, *_file) resolve against\n"
    "the matrix file's folder. Every run config is validated before the first run starts.\n"
    "Each run is `clothmpc run` in its own process, at most N at once (default: the number of\n"
    "cores), into DIR/runs/<hash> (hash of the resolved config, plug-in versions, data files),\n"
    "with point.json, stderr.txt and, for a run that fails, crashes or exceeds --time-limit-s\n"
    "(killed), failed.json. DIR (default runs/sweeps/<name>) also receives matrix.resolved.json\n"
    "and results.csv (rebuilt from the run folders). Started again on the same DIR (or with\n"
    "--resume), finished runs (kpis.json) are skipped; failed and unfinished ones rerun.\n"
    "--dry-run validates and prints the plan as JSON; nothing is written.\n"
    "Exit status: 0 every run finished, 1 some failed, 2 bad input.\n";

struct Options {
  fs::path matrix;
  fs::path out;
  int jobs = 0;
  bool resume = false;
  bool dry_run = false;
  double time_limit_s = 0;
};

Options ParseOptions(int argc, char** argv, int first) {
  Options o;
  for (int i = first; i < argc; ++i) {
    const std::string s = argv[i];
    auto value = [&]() {
      if (i + 1 >= argc) throw InputError(s + " needs a value; see clothmpc sweep --help");
      return std::string(argv[++i]);
    };
    if (s == "--help" || s == "-h") {
      std::cout << kSweepHelp;
      std::exit(0);
    } else if (s == "-j" || s == "--jobs" || (s.size() > 2 && s.compare(0, 2, "-j") == 0)) {
      const std::string v = s.size() > 2 && s != "--jobs" ? s.substr(2) : value();
      char* end = nullptr;
      const long n = std::strtol(v.c_str(), &end, 10);
      if (v.empty() || *end != '\0' || n < 1 || n > 1024) throw InputError(s + " " + v + ": expected an integer in [1, 1024]");
      o.jobs = static_cast<int>(n);
    } else if (s == "--resume") {
      o.resume = true;
    } else if (s == "--dry-run") {
      o.dry_run = true;
    } else if (s == "--out") {
      o.out = value();
    } else if (s == "--time-limit-s") {
      const std::string v = value();
      char* end = nullptr;
      o.time_limit_s = std::strtod(v.c_str(), &end);
      if (v.empty() || *end != '\0' || !(o.time_limit_s > 0)) throw InputError("--time-limit-s " + v + ": expected a number of seconds > 0");
    } else if (!s.empty() && s[0] == '-') {
      throw InputError("unknown option " + s + "; see clothmpc sweep --help");
    } else if (o.matrix.empty()) {
      o.matrix = s;
    } else {
      throw InputError("clothmpc sweep takes exactly one MATRIX file; see --help");
    }
  }
  if (o.matrix.empty()) throw InputError("clothmpc sweep needs a MATRIX file; see --help");
  if (o.jobs == 0) o.jobs = std::max(1u, std::thread::hardware_concurrency());
  return o;
}

// ---------------------------------------------------------------------------------------
// The matrix file.

struct Axis {
  std::string pointer;
  json values;  // non-empty array
};

struct Matrix {
  fs::path file;      // as given (error messages)
  fs::path dir;       // absolute folder of the file
  std::string name;
  fs::path base;      // absolute
  json set = json::object();
  std::vector<Axis> axes;
  std::vector<std::vector<int>> groups;  // axis indices; crossed in this order, first outermost
  int repetitions = 1;
  bool has_seed0 = false;
  int64_t seed0 = 0;
  json definition;    // the file's content (compared on resume)
};

std::string Issue(const Matrix& m, const std::string& pointer, const json& value, const std::string& allowed) {
  return m.file.string() + ": " + pointer + " = " + config::ValueText(value) + "; " + allowed;
}

std::string Missing(const Matrix& m, const std::string& pointer, const std::string& allowed) {
  return m.file.string() + ": " + pointer + " is missing; " + allowed;
}

std::string ReadText(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void CheckKeys(const Matrix& m, const json& obj, const std::string& at, const std::vector<std::string>& allowed) {
  for (auto it = obj.begin(); it != obj.end(); ++it) {
    if (std::find(allowed.begin(), allowed.end(), it.key()) == allowed.end()) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      throw InputError(Issue(m, at + "/" + config::EscapeToken(it.key()), it.value(), "unknown key; allowed: " + list));
    }
  }
}

bool ValidPointer(const std::string& p) {
  if (p.empty() || p[0] != '/') return false;
  try {
    json::json_pointer ptr(p);
    return true;
  } catch (const json::exception&) {
    return false;
  }
}

Matrix ReadMatrix(const fs::path& file) {
  Matrix m;
  m.file = file;
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) throw InputError(file.string() + ": no such matrix file");
  m.dir = fs::absolute(file).parent_path();
  const json d = config::ReadJsonObjectFile(file);  // the config loader's file:line errors
  m.definition = d;
  CheckKeys(m, d, "", {"format", "name", "description", "base", "set", "axes", "zip", "repetitions", "seed0", "plot"});
  if (!d.contains("format")) throw InputError(Missing(m, "/format", std::string("expected \"") + kFormat + "\""));
  if (d["format"] != kFormat) throw InputError(Issue(m, "/format", d["format"], std::string("expected \"") + kFormat + "\""));

  m.name = file.stem().string();
  if (d.contains("name")) {
    const json& n = d["name"];
    const bool ok = n.is_string() && !n.get<std::string>().empty() &&
                    n.get<std::string>().find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_.-") == std::string::npos;
    if (!ok) throw InputError(Issue(m, "/name", n, "expected a non-empty string of letters, digits, _ . -"));
    m.name = n.get<std::string>();
  }
  if (d.contains("description") && !d["description"].is_string()) throw InputError(Issue(m, "/description", d["description"], "expected a string"));
  // /plot is read by `clothmpc plot` (from matrix.resolved.json), not by the sweep.
  if (d.contains("plot") && !d["plot"].is_object()) throw InputError(Issue(m, "/plot", d["plot"], "expected an object (the figure of `clothmpc plot`, e.g. {\"figure\": \"hp_analysis\"})"));

  if (!d.contains("base")) throw InputError(Missing(m, "/base", "expected the path of the base config (relative to the matrix file)"));
  if (!d["base"].is_string() || d["base"].get<std::string>().empty()) throw InputError(Issue(m, "/base", d["base"], "expected the path of the base config (relative to the matrix file)"));
  m.base = fs::path(d["base"].get<std::string>());
  if (m.base.is_relative()) m.base = (m.dir / m.base).lexically_normal();
  if (!fs::is_regular_file(m.base, ec)) throw InputError(Issue(m, "/base", d["base"], "no such file (resolved to " + m.base.string() + ")"));

  if (d.contains("set")) {
    if (!d["set"].is_object()) throw InputError(Issue(m, "/set", d["set"], "expected an object {\"/json/pointer\": value, ...}"));
    for (auto it = d["set"].begin(); it != d["set"].end(); ++it) {
      if (!ValidPointer(it.key()) || it.key() == "/extends") {
        throw InputError(Issue(m, "/set", json(it.key()), "expected a JSON pointer such as \"/controller/ts_s\" as each key"));
      }
    }
    m.set = d["set"];
  }

  if (!d.contains("axes")) throw InputError(Missing(m, "/axes", "expected a list of {\"pointer\": \"/json/pointer\", \"values\": [...]}"));
  if (!d["axes"].is_array()) throw InputError(Issue(m, "/axes", d["axes"], "expected a list of {\"pointer\": \"/json/pointer\", \"values\": [...]}"));
  for (size_t i = 0; i < d["axes"].size(); ++i) {
    const json& a = d["axes"][i];
    const std::string at = "/axes/" + std::to_string(i);
    if (!a.is_object()) throw InputError(Issue(m, at, a, "expected {\"pointer\": \"/json/pointer\", \"values\": [...]}"));
    CheckKeys(m, a, at, {"pointer", "values"});
    if (!a.contains("pointer")) throw InputError(Missing(m, at + "/pointer", "expected a JSON pointer such as \"/controller/ts_s\""));
    if (!a["pointer"].is_string() || !ValidPointer(a["pointer"].get<std::string>()) || a["pointer"] == "/extends") {
      throw InputError(Issue(m, at + "/pointer", a["pointer"], "expected a JSON pointer such as \"/controller/ts_s\""));
    }
    if (!a.contains("values")) throw InputError(Missing(m, at + "/values", "expected a non-empty list of values"));
    if (!a["values"].is_array() || a["values"].empty()) throw InputError(Issue(m, at + "/values", a["values"], "expected a non-empty list of values"));
    const std::string p = a["pointer"].get<std::string>();
    for (size_t k = 0; k < m.axes.size(); ++k) {
      const std::string& q = m.axes[k].pointer;
      const bool overlap = p == q || (p.size() > q.size() && p.compare(0, q.size(), q) == 0 && p[q.size()] == '/') ||
                           (q.size() > p.size() && q.compare(0, p.size(), p) == 0 && q[p.size()] == '/');
      if (overlap) throw InputError(Issue(m, at + "/pointer", a["pointer"], "overlaps /axes/" + std::to_string(k) + " (" + q + "); each axis must set its own part of the config"));
    }
    if (m.set.contains(p)) throw InputError(Issue(m, at + "/pointer", a["pointer"], "is also in /set; an axis and /set cannot set the same value"));
    m.axes.push_back({p, a["values"]});
  }

  // Zip groups: axes named together advance together; the other axes are groups of one.
  std::vector<int> group_of(m.axes.size(), -1);
  std::vector<std::vector<int>> zips;
  if (d.contains("zip")) {
    const json& z = d["zip"];
    if (!z.is_array()) throw InputError(Issue(m, "/zip", z, "expected a list of groups, each a list of axis pointers"));
    for (size_t g = 0; g < z.size(); ++g) {
      const std::string at = "/zip/" + std::to_string(g);
      if (!z[g].is_array() || z[g].size() < 2) throw InputError(Issue(m, at, z[g], "expected a list of at least 2 axis pointers"));
      std::vector<int> members;
      for (size_t k = 0; k < z[g].size(); ++k) {
        const json& p = z[g][k];
        int found = -1;
        for (size_t i = 0; i < m.axes.size(); ++i) {
          if (p.is_string() && m.axes[i].pointer == p.get<std::string>()) found = static_cast<int>(i);
        }
        std::string known;
        for (const auto& a : m.axes) known += (known.empty() ? "" : ", ") + a.pointer;
        if (found < 0) throw InputError(Issue(m, at + "/" + std::to_string(k), p, "expected the pointer of an axis: " + known));
        if (group_of[found] >= 0) throw InputError(Issue(m, at + "/" + std::to_string(k), p, "this axis is already in /zip/" + std::to_string(group_of[found])));
        const size_t n0 = m.axes[members.empty() ? found : members[0]].values.size();
        if (m.axes[found].values.size() != n0) {
          throw InputError(Issue(m, at + "/" + std::to_string(k), p,
                                 "zipped axes need the same number of values: " + m.axes[members[0]].pointer + " has " +
                                     std::to_string(n0) + ", this one " + std::to_string(m.axes[found].values.size())));
        }
        group_of[found] = static_cast<int>(g);
        members.push_back(found);
      }
      zips.push_back(members);
    }
  }
  std::vector<bool> placed(zips.size(), false);
  for (size_t i = 0; i < m.axes.size(); ++i) {
    if (group_of[i] < 0) {
      m.groups.push_back({static_cast<int>(i)});
    } else if (!placed[group_of[i]]) {
      placed[group_of[i]] = true;
      m.groups.push_back(zips[group_of[i]]);
    }
  }

  if (d.contains("repetitions")) {
    const json& r = d["repetitions"];
    if (!r.is_number_integer() || r.get<int64_t>() < 1 || r.get<int64_t>() > 10000) throw InputError(Issue(m, "/repetitions", r, "expected an integer in [1, 10000]"));
    m.repetitions = r.get<int>();
  }
  if (d.contains("seed0")) {
    const json& s = d["seed0"];
    if (!s.is_number_integer() || s.get<int64_t>() < 0) throw InputError(Issue(m, "/seed0", s, "expected an integer >= 0"));
    m.has_seed0 = true;
    m.seed0 = s.get<int64_t>();
  }
  return m;
}

// ---------------------------------------------------------------------------------------
// Points, resolved configs and hashes.

struct Run {
  int index = 0;                  // 0-based, in plan order
  std::vector<int> value_index;   // per axis
  int repetition = 0;
  int64_t seed = 0;
  json point = json::object();    // axis pointer -> value
  json config;                    // the resolved config, paths absolute
  std::string hash;
  fs::path folder;
};

// Values at these pointers are file or folder paths: made absolute so that the resolved
// config runs from its run folder, and (files) hashed by content.
bool IsPathPointer(const std::string& p) {
  if (p == "/reference/trajectory" || p.rfind("/plugin_path/", 0) == 0) return true;
  const std::string last = p.substr(p.rfind('/') + 1);
  return last.size() > 5 && last.compare(last.size() - 5, 5, "_file") == 0;
}

// Makes relative path strings inside `value` (set at `pointer`) absolute against `dir`.
void AbsolutizeUnder(json& value, const std::string& pointer, const fs::path& dir) {
  if (value.is_object()) {
    for (auto it = value.begin(); it != value.end(); ++it) AbsolutizeUnder(it.value(), pointer + "/" + config::EscapeToken(it.key()), dir);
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
    for (auto it = value.begin(); it != value.end(); ++it) AbsolutizeDocument(it.value(), pointer + "/" + config::EscapeToken(it.key()), doc);
  } else if (value.is_array()) {
    for (size_t i = 0; i < value.size(); ++i) AbsolutizeDocument(value[i], pointer + "/" + std::to_string(i), doc);
  } else if (value.is_string() && IsPathPointer(pointer)) {
    const fs::path p = value.get<std::string>();
    if (p.empty() || p.is_absolute()) return;
    const bool file_key = pointer.size() > 5 && pointer.compare(pointer.size() - 5, 5, "_file") == 0;
    const fs::path dir = file_key ? fs::absolute(doc.path).parent_path() : fs::absolute(doc.DirOf(pointer));
    value = (dir / p).lexically_normal().string();
  }
}

void CollectPlugins(const json& v, const std::string& pointer, std::vector<std::pair<std::string, std::string>>& out) {
  if (v.is_object()) {
    if (v.contains("plugin") && v["plugin"].is_string()) out.emplace_back(pointer, v["plugin"].get<std::string>());
    for (auto it = v.begin(); it != v.end(); ++it) CollectPlugins(it.value(), pointer + "/" + config::EscapeToken(it.key()), out);
  } else if (v.is_array()) {
    for (size_t i = 0; i < v.size(); ++i) CollectPlugins(v[i], pointer + "/" + std::to_string(i), out);
  }
}

void CollectFiles(const json& v, const std::string& pointer, std::vector<std::pair<std::string, std::string>>& out) {
  if (v.is_object()) {
    for (auto it = v.begin(); it != v.end(); ++it) CollectFiles(it.value(), pointer + "/" + config::EscapeToken(it.key()), out);
  } else if (v.is_array()) {
    for (size_t i = 0; i < v.size(); ++i) CollectFiles(v[i], pointer + "/" + std::to_string(i), out);
  } else if (v.is_string() && IsPathPointer(pointer) && pointer.rfind("/plugin_path/", 0) != 0 && !v.get<std::string>().empty()) {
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
  std::vector<std::pair<std::string, std::string>> plugins;
  CollectPlugins(config, "", plugins);
  for (const auto& [pointer, name] : plugins) {
    const loader::Plugin* p = registry.Find(loader::KindFromName(name.substr(0, name.find('/'))), name);
    h = Fnv1a64("\nplugin " + pointer + " " + name + " " + (p ? p->version : std::string("?")), h);
  }
  std::vector<std::pair<std::string, std::string>> files;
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
    const reference::Trajectory t = reference::ResolveNumbered(traj.get<int>(), config["reference"].value("source", "auto"),
                                                               ProjectDir(), DataDir());
    h = Fnv1a64("\ntrajectory " + t.name + " ", h);
    for (const reference::Row& r : t.rows) h = Fnv1a64(std::string_view(reinterpret_cast<const char*>(r.data()), sizeof(double) * 6), h);
  }
  return Hex16(h);
}

std::string SetText(const std::string& pointer, const json& value) { return pointer + "=" + value.dump(); }

// Prefixes each line of a config error with where in the matrix the point comes from; an
// error on a value an axis set names that axis value.
std::string PointError(const Matrix& m, const Run& r, int total, const std::string& what) {
  std::istringstream lines(what);
  std::string line, out;
  while (std::getline(lines, line)) {
    std::string where = "/axes";
    std::string body = line;
    if (body.rfind("--set: ", 0) == 0) body = body.substr(7);
    for (size_t i = 0; i < m.axes.size(); ++i) {
      const std::string& p = m.axes[i].pointer;
      if (body.compare(0, p.size(), p) == 0 && (body.size() == p.size() || body[p.size()] == ' ' || body[p.size()] == '/')) {
        where = "/axes/" + std::to_string(i) + "/values/" + std::to_string(r.value_index[i]);
      }
    }
    if (where == "/axes") {
      for (auto it = m.set.begin(); it != m.set.end(); ++it) {
        if (body.compare(0, it.key().size(), it.key()) == 0) where = "/set/" + config::EscapeToken(it.key());
      }
    }
    if (where == "/axes" && body.rfind("/seed ", 0) == 0 && m.repetitions > 1) where = "/seed0";
    out += (out.empty() ? "" : "\n") + m.file.string() + ": " + where + " (run " + std::to_string(r.index + 1) + " of " +
           std::to_string(total) + "): " + body;
  }
  return out;
}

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

// Resolves and validates every run (runner::LoadAndValidate, as `clothmpc run` would, with
// the matrix's /set and the point's axis values as --set overrides), then hashes it.
void Resolve(const Matrix& m, std::vector<Run>& runs, const fs::path& out) {
  // The base alone first: its errors are the base file's, and its /seed is seed0's default.
  runner::ValidatedConfig base = runner::LoadAndValidate(m.base, {});
  const int64_t seed0 = m.has_seed0 ? m.seed0 : base.doc.value.value("seed", int64_t{0});
  for (size_t a = 0; a < m.axes.size(); ++a) {
    // A pointer must name a value of the base config (defaults filled) or a new key in one of
    // its objects (the schema then checks the key).
    const json::json_pointer ptr(m.axes[a].pointer);
    const json& v = base.doc.value;
    if (!v.contains(ptr) && !(v.contains(ptr.parent_pointer()) && v[ptr.parent_pointer()].is_object())) {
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
      json v = cfg.doc.value;
      AbsolutizeDocument(v, "", cfg.doc);
      r.seed = v.value("seed", r.seed);
      r.hash = RunHash(v, cfg.registry);
      r.config = std::move(v);
    } catch (const InputError& e) {
      throw InputError(PointError(m, r, total, e.what()));
    }
    const auto [it, fresh] = seen.emplace(r.hash, r.index);
    if (!fresh) {
      throw InputError(m.file.string() + ": /axes (run " + std::to_string(r.index + 1) + " of " + std::to_string(total) + ") = " +
                       config::ValueText(r.point) + "; resolves to the same config as run " + std::to_string(it->second + 1) +
                       " (hash " + r.hash + "); every point must differ");
    }
    r.folder = out / "runs" / r.hash;
  }
}

// ---------------------------------------------------------------------------------------
// Run folders, results.csv.

bool Finished(const Run& r) {
  std::error_code ec;
  return fs::is_regular_file(r.folder / "kpis.json", ec);
}

std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string CellText(const json& v) { return v.is_string() ? v.get<std::string>() : v.dump(); }

void FlattenScalars(const json& v, const std::string& prefix, std::vector<std::pair<std::string, json>>& out) {
  for (auto it = v.begin(); it != v.end(); ++it) {
    const std::string name = prefix.empty() ? it.key() : prefix + "." + it.key();
    if (it.value().is_number()) {
      out.emplace_back(name, it.value());
    } else if (it.value().is_object()) {
      FlattenScalars(it.value(), name, out);
    }
  }
}

// Rebuilds DIR/results.csv from the run folders of the plan (one row per run, in plan order).
void WriteResults(const fs::path& out, const Matrix& m, const std::vector<Run>& runs) {
  std::vector<std::string> kpi_names;
  std::vector<std::map<std::string, json>> kpis(runs.size());
  std::vector<std::string> status(runs.size(), "pending");
  for (size_t i = 0; i < runs.size(); ++i) {
    std::error_code ec;
    if (Finished(runs[i])) {
      try {
        std::vector<std::pair<std::string, json>> flat;
        FlattenScalars(json::parse(ReadText(runs[i].folder / "kpis.json")), "", flat);
        for (auto& [name, value] : flat) {
          if (std::find(kpi_names.begin(), kpi_names.end(), name) == kpi_names.end()) kpi_names.push_back(name);
          kpis[i][name] = value;
        }
        status[i] = "ok";
      } catch (const json::exception&) {
        status[i] = "failed";  // unreadable kpis.json: never happens with atomic writes
      }
    } else if (fs::exists(runs[i].folder / "failed.json", ec)) {
      status[i] = "failed";
    }
  }
  std::string csv = "hash";
  for (const Axis& a : m.axes) csv += "," + CsvField(a.pointer);
  csv += ",seed,status";
  for (const auto& k : kpi_names) csv += "," + CsvField(k);
  csv += "\n";
  for (size_t i = 0; i < runs.size(); ++i) {
    csv += runs[i].hash;
    for (const Axis& a : m.axes) csv += "," + CsvField(CellText(runs[i].point[a.pointer]));
    csv += "," + std::to_string(runs[i].seed) + "," + status[i];
    for (const auto& k : kpi_names) {
      const auto it = kpis[i].find(k);
      csv += "," + (it == kpis[i].end() ? std::string() : it->second.dump());
    }
    csv += "\n";
  }
  WriteFileAtomically(out / "results.csv", csv);
}

json MatrixResolved(const Matrix& m, const std::vector<Run>& runs) {
  json list = json::array();
  for (const Run& r : runs) list.push_back({{"index", r.index}, {"hash", r.hash}, {"point", r.point}, {"seed", r.seed}});
  return {{"format", "clothmpc-sweep-resolved/1"},
          {"matrix_file", fs::absolute(m.file).lexically_normal().string()},
          {"base", m.base.string()},
          {"matrix", m.definition},
          {"runs", list}};
}

std::string Tail(const fs::path& file, size_t max_bytes, int max_lines) {
  std::string s = ReadText(file);
  if (s.size() > max_bytes) s = s.substr(s.size() - max_bytes);
  size_t pos = s.size();
  for (int n = 0; n <= max_lines && pos != std::string::npos && pos > 0; ++n) pos = s.rfind('\n', pos - 1);
  if (pos != std::string::npos && pos > 0) s = s.substr(pos + 1);
  return s;
}

// ---------------------------------------------------------------------------------------
// The process pool.

fs::path SelfExe() {
  std::error_code ec;
  fs::path p = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw RuntimeError("cannot find the clothmpc binary (/proc/self/exe: " + ec.message() + ")");
  return p;
}

struct Child {
  int run = 0;
  Clock::time_point start;
  bool timed_out = false;
};

pid_t Launch(const fs::path& exe, const Run& r) {
  const std::string exe_s = exe.string(), cfg = (r.folder / "run.config.json").string(), folder = r.folder.string();
  const std::string err = (r.folder / "stderr.txt").string();
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0) throw RuntimeError(std::string("fork failed: ") + std::strerror(errno));
  if (pid == 0) {
    // A killed sweep takes its runs with it, so a resume never races a stray run.
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != parent) ::_exit(127);
    const int null_fd = ::open("/dev/null", O_RDWR);
    const int err_fd = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (null_fd >= 0) {
      ::dup2(null_fd, 0);
      ::dup2(null_fd, 1);
    }
    if (err_fd >= 0) ::dup2(err_fd, 2);
    std::vector<const char*> argv = {exe_s.c_str(), "run", cfg.c_str(), "--out", folder.c_str(), "-q", nullptr};
    ::execv(exe_s.c_str(), const_cast<char* const*>(argv.data()));
    std::fprintf(stderr, "clothmpc sweep: exec %s failed: %s\n", exe_s.c_str(), std::strerror(errno));
    ::_exit(127);
  }
  return pid;
}

std::string Duration(double s) {
  char buf[32];
  const long t = static_cast<long>(s + 0.5);
  if (t >= 3600) {
    std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", t / 3600, (t / 60) % 60, t % 60);
  } else {
    std::snprintf(buf, sizeof buf, "%ld:%02ld", t / 60, t % 60);
  }
  return buf;
}

}  // namespace

int SweepCommand(int argc, char** argv, int first) {
  const Options o = ParseOptions(argc, argv, first);
  const Matrix m = ReadMatrix(o.matrix);
  const fs::path out = o.out.empty() ? fs::path("runs") / "sweeps" / m.name : o.out;
  std::vector<Run> runs = Plan(m);
  Resolve(m, runs, out);  // throws before anything is written
  const int total = static_cast<int>(runs.size());
  const json resolved = MatrixResolved(m, runs);

  // An existing DIR is resumed when it holds the same matrix; another matrix needs --resume.
  std::error_code ec;
  const fs::path resolved_file = out / "matrix.resolved.json";
  if (fs::exists(out, ec) && !o.resume) {
    if (fs::exists(resolved_file, ec)) {
      json old;
      try {
        old = json::parse(ReadText(resolved_file));
      } catch (const json::exception&) {
      }
      if (!old.is_object() || old.value("matrix", json()) != m.definition) {
        throw InputError(out.string() + ": holds a sweep of another matrix (" + resolved_file.string() +
                         "); use --resume to run this matrix into it, or another --out");
      }
    } else if (!fs::is_empty(out, ec)) {
      throw InputError(out.string() + ": exists and is not a sweep folder (no matrix.resolved.json); choose another --out");
    }
  }

  if (o.dry_run) {
    json list = json::array();
    for (const Run& r : runs) {
      list.push_back({{"index", r.index}, {"hash", r.hash}, {"point", r.point}, {"seed", r.seed},
                      {"folder", r.folder.string()}, {"status", Finished(r) ? "done" : "todo"}});
    }
    std::cout << json({{"name", m.name}, {"out", out.string()}, {"total", total}, {"runs", list}}).dump(2) << "\n";
    return 0;
  }

  fs::create_directories(out / "runs", ec);
  if (ec) throw RuntimeError(out.string() + ": cannot create the sweep folder (" + ec.message() + ")");
  WriteFileAtomically(resolved_file, resolved.dump(2) + "\n");

  std::vector<int> todo;
  for (const Run& r : runs) {
    if (!Finished(r)) todo.push_back(r.index);
  }
  const int skipped = total - static_cast<int>(todo.size());
  WriteResults(out, m, runs);

  const fs::path exe = SelfExe();
  const bool tty = ::isatty(2);
  const auto t0 = Clock::now();
  std::map<pid_t, Child> running;
  size_t next = 0;
  int finished = 0, failed = 0;
  auto last_progress = Clock::time_point();
  auto progress = [&](bool force) {
    const auto now = Clock::now();
    // On a terminal one line redrawn 4 times a second; in a log one line per finished run.
    if (!force && (!tty || now - last_progress < std::chrono::milliseconds(250))) return;
    last_progress = now;
    const double elapsed = std::chrono::duration<double>(now - t0).count();
    const int remaining = static_cast<int>(todo.size()) - finished - failed;
    std::string eta = "?";
    if (finished + failed > 0) eta = Duration(elapsed / (finished + failed) * remaining);
    if (remaining == 0) eta = "0:00";
    char line[256];
    std::snprintf(line, sizeof line, "sweep %s: %d/%d done, %d failed, %d running, %s elapsed, ETA %s", m.name.c_str(),
                  skipped + finished + failed, total, failed, static_cast<int>(running.size()), Duration(elapsed).c_str(),
                  eta.c_str());
    if (tty) {
      std::fprintf(stderr, "\r\033[K%s", line);
    } else {
      std::fprintf(stderr, "%s\n", line);
    }
  };
  if (skipped > 0) std::fprintf(stderr, "sweep %s: %d of %d runs already finished in %s (skipped)\n", m.name.c_str(), skipped, total, out.string().c_str());

  while (next < todo.size() || !running.empty()) {
    while (next < todo.size() && static_cast<int>(running.size()) < o.jobs) {
      const Run& r = runs[todo[next++]];
      fs::create_directories(r.folder, ec);
      if (ec) throw RuntimeError(r.folder.string() + ": cannot create the run folder (" + ec.message() + ")");
      fs::remove(r.folder / "failed.json", ec);
      json point = {{"index", r.index}, {"hash", r.hash}, {"axes", r.point}, {"seed", r.seed}, {"repetition", r.repetition}};
      WriteFileAtomically(r.folder / "point.json", point.dump(2) + "\n");
      WriteFileAtomically(r.folder / "run.config.json", r.config.dump(2) + "\n");
      running[Launch(exe, r)] = Child{r.index, Clock::now(), false};
      progress(false);
    }
    int status = 0;
    const pid_t pid = ::waitpid(-1, &status, WNOHANG);
    if (pid > 0 && running.count(pid)) {
      const Child c = running[pid];
      running.erase(pid);
      const Run& r = runs[c.run];
      const double wall = std::chrono::duration<double>(Clock::now() - c.start).count();
      if (WIFEXITED(status) && WEXITSTATUS(status) == 0 && Finished(r)) {
        ++finished;
      } else {
        ++failed;
        json f = {{"hash", r.hash}, {"point", r.point}, {"seed", r.seed}, {"wall_time_s", wall},
                  {"command", {exe.string(), "run", (r.folder / "run.config.json").string(), "--out", r.folder.string(), "-q"}}};
        f["exit_status"] = WIFEXITED(status) ? json(WEXITSTATUS(status)) : json();
        f["signal"] = WIFSIGNALED(status) ? json(WTERMSIG(status)) : json();
        f["timed_out"] = c.timed_out;
        if (c.timed_out) f["time_limit_s"] = o.time_limit_s;
        std::string why = c.timed_out ? "killed after the time limit of " + json(o.time_limit_s).dump() + " s"
                          : WIFSIGNALED(status) ? "killed by signal " + std::to_string(WTERMSIG(status)) + " (" + strsignal(WTERMSIG(status)) + ")"
                          : WEXITSTATUS(status) == 0 ? std::string("exited 0 without writing kpis.json")
                                                     : "exit status " + std::to_string(WEXITSTATUS(status));
        f["reason"] = why;
        f["stderr_tail"] = Tail(r.folder / "stderr.txt", 4000, 20);
        WriteFileAtomically(r.folder / "failed.json", f.dump(2) + "\n");
        if (tty) std::fprintf(stderr, "\r\033[K");
        std::fprintf(stderr, "sweep %s: run %d (%s) failed: %s\n", m.name.c_str(), r.index + 1, r.hash.c_str(), why.c_str());
      }
      WriteResults(out, m, runs);
      progress(true);
      continue;
    }
    if (pid < 0 && errno != EINTR && errno != ECHILD) throw RuntimeError(std::string("waitpid failed: ") + std::strerror(errno));
    if (o.time_limit_s > 0) {
      const auto now = Clock::now();
      for (auto& [cpid, c] : running) {
        if (!c.timed_out && std::chrono::duration<double>(now - c.start).count() > o.time_limit_s) {
          c.timed_out = true;
          ::kill(cpid, SIGKILL);
        }
      }
    }
    progress(false);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  WriteResults(out, m, runs);
  if (tty) std::fprintf(stderr, "\r\033[K");
  int failed_total = 0;
  for (const Run& r : runs) failed_total += Finished(r) ? 0 : 1;
  const double elapsed = std::chrono::duration<double>(Clock::now() - t0).count();
  std::printf("sweep %s: %d runs, %d ok (%d skipped as finished), %d failed, %.1f s at -j %d\n  wrote %s/{matrix.resolved.json, results.csv, runs/}\n",
              m.name.c_str(), total, total - failed_total, skipped, failed_total, elapsed, o.jobs, out.string().c_str());
  if (failed_total > 0) {
    std::fprintf(stderr, "sweep %s: %d of %d runs failed; see %s/runs/<hash>/failed.json (rerun with the same command)\n",
                 m.name.c_str(), failed_total, total, out.string().c_str());
    return 1;
  }
  return 0;
}

}  // namespace clothmpc::app
