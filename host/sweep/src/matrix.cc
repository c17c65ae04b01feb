#include "clothmpc/sweep/matrix.h"

#include <algorithm>
#include <system_error>

#include "clothmpc/common/error.h"
#include "clothmpc/common/input_file.h"
#include "clothmpc/config/config.h"

namespace clothmpc::sweep {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const char* kAxesShape = "expected a list of {\"pointer\": \"/json/pointer\", \"values\": [...]}";
const char* kPointerShape = "expected a JSON pointer such as \"/controller/ts_s\"";
const char* kBaseShape = "expected the path of the base config (relative to the matrix file)";
const char* kNameChars = "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_.-";

std::string Missing(const Matrix& m, const std::string& pointer, const std::string& allowed) {
  return m.file.string() + ": " + pointer + " is missing; " + allowed;
}

std::string Quoted(const char* s) { return std::string("expected \"") + s + "\""; }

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

// True when one pointer is the other or names a part of it (/a and /a/b).
bool Overlap(const std::string& p, const std::string& q) {
  auto under = [](const std::string& a, const std::string& b) {
    return a.size() > b.size() && a.compare(0, b.size(), b) == 0 && a[b.size()] == '/';
  };
  return p == q || under(p, q) || under(q, p);
}

void ReadHeader(Matrix& m, const json& d) {
  CheckKeys(m, d, "",
            {"format", "name", "description", "base", "set", "axes", "zip", "repetitions", "seed0", "plot"});
  if (!d.contains("format")) throw InputError(Missing(m, "/format", Quoted(kFormat)));
  if (d["format"] != kFormat) throw InputError(Issue(m, "/format", d["format"], Quoted(kFormat)));

  m.name = m.file.stem().string();
  if (d.contains("name")) {
    const json& n = d["name"];
    const bool ok = n.is_string() && !n.get<std::string>().empty() &&
                    n.get<std::string>().find_first_not_of(kNameChars) == std::string::npos;
    if (!ok) throw InputError(Issue(m, "/name", n, "expected a non-empty string of letters, digits, _ . -"));
    m.name = n.get<std::string>();
  }
  if (d.contains("description") && !d["description"].is_string()) {
    throw InputError(Issue(m, "/description", d["description"], "expected a string"));
  }
  // /plot is read by `clothmpc plot` (from matrix.resolved.json), not by the sweep.
  if (d.contains("plot") && !d["plot"].is_object()) {
    throw InputError(Issue(m, "/plot", d["plot"],
                           "expected an object (the figure of `clothmpc plot`, e.g. {\"figure\": \"hp_analysis\"})"));
  }

  if (!d.contains("base")) throw InputError(Missing(m, "/base", kBaseShape));
  if (!d["base"].is_string() || d["base"].get<std::string>().empty()) {
    throw InputError(Issue(m, "/base", d["base"], kBaseShape));
  }
  m.base = fs::path(d["base"].get<std::string>());
  if (m.base.is_relative()) m.base = (m.dir / m.base).lexically_normal();
  std::error_code ec;
  if (!fs::is_regular_file(m.base, ec)) {
    throw InputError(Issue(m, "/base", d["base"], "no such file (resolved to " + m.base.string() + ")"));
  }

  if (d.contains("set")) {
    if (!d["set"].is_object()) {
      throw InputError(Issue(m, "/set", d["set"], "expected an object {\"/json/pointer\": value, ...}"));
    }
    for (auto it = d["set"].begin(); it != d["set"].end(); ++it) {
      if (!ValidPointer(it.key()) || it.key() == "/extends") {
        throw InputError(Issue(m, "/set", json(it.key()), std::string(kPointerShape) + " as each key"));
      }
    }
    m.set = d["set"];
  }
}

void ReadAxes(Matrix& m, const json& d) {
  if (!d.contains("axes")) throw InputError(Missing(m, "/axes", kAxesShape));
  if (!d["axes"].is_array()) throw InputError(Issue(m, "/axes", d["axes"], kAxesShape));
  for (size_t i = 0; i < d["axes"].size(); ++i) {
    const json& a = d["axes"][i];
    const std::string at = "/axes/" + std::to_string(i);
    if (!a.is_object()) {
      throw InputError(Issue(m, at, a, "expected {\"pointer\": \"/json/pointer\", \"values\": [...]}"));
    }
    CheckKeys(m, a, at, {"pointer", "values"});
    if (!a.contains("pointer")) throw InputError(Missing(m, at + "/pointer", kPointerShape));
    if (!a["pointer"].is_string() || !ValidPointer(a["pointer"].get<std::string>()) || a["pointer"] == "/extends") {
      throw InputError(Issue(m, at + "/pointer", a["pointer"], kPointerShape));
    }
    if (!a.contains("values")) throw InputError(Missing(m, at + "/values", "expected a non-empty list of values"));
    if (!a["values"].is_array() || a["values"].empty()) {
      throw InputError(Issue(m, at + "/values", a["values"], "expected a non-empty list of values"));
    }
    const std::string p = a["pointer"].get<std::string>();
    for (size_t k = 0; k < m.axes.size(); ++k) {
      const std::string& q = m.axes[k].pointer;
      if (Overlap(p, q)) {
        throw InputError(Issue(m, at + "/pointer", a["pointer"],
                               "overlaps /axes/" + std::to_string(k) + " (" + q +
                                   "); each axis must set its own part of the config"));
      }
    }
    if (m.set.contains(p)) {
      throw InputError(Issue(m, at + "/pointer", a["pointer"],
                             "is also in /set; an axis and /set cannot set the same value"));
    }
    m.axes.push_back({p, a["values"]});
  }
}

// Zip groups: axes named together advance together; the other axes are groups of one.
void ReadGroups(Matrix& m, const json& d) {
  std::vector<int> group_of(m.axes.size(), -1);
  std::vector<std::vector<int>> zips;
  if (d.contains("zip")) {
    const json& z = d["zip"];
    if (!z.is_array()) {
      throw InputError(Issue(m, "/zip", z, "expected a list of groups, each a list of axis pointers"));
    }
    std::string known;
    for (const auto& a : m.axes) known += (known.empty() ? "" : ", ") + a.pointer;
    for (size_t g = 0; g < z.size(); ++g) {
      const std::string at = "/zip/" + std::to_string(g);
      if (!z[g].is_array() || z[g].size() < 2) {
        throw InputError(Issue(m, at, z[g], "expected a list of at least 2 axis pointers"));
      }
      std::vector<int> members;
      for (size_t k = 0; k < z[g].size(); ++k) {
        const json& p = z[g][k];
        const std::string pk = at + "/" + std::to_string(k);
        int found = -1;
        for (size_t i = 0; i < m.axes.size(); ++i) {
          if (p.is_string() && m.axes[i].pointer == p.get<std::string>()) found = static_cast<int>(i);
        }
        if (found < 0) throw InputError(Issue(m, pk, p, "expected the pointer of an axis: " + known));
        if (group_of[found] >= 0) {
          throw InputError(Issue(m, pk, p, "this axis is already in /zip/" + std::to_string(group_of[found])));
        }
        const size_t n0 = m.axes[members.empty() ? found : members[0]].values.size();
        if (m.axes[found].values.size() != n0) {
          throw InputError(Issue(m, pk, p,
                                 "zipped axes need the same number of values: " + m.axes[members[0]].pointer +
                                     " has " + std::to_string(n0) + ", this one " +
                                     std::to_string(m.axes[found].values.size())));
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
}

void ReadRepetitions(Matrix& m, const json& d) {
  if (d.contains("repetitions")) {
    const json& r = d["repetitions"];
    if (!r.is_number_integer() || r.get<int64_t>() < 1 || r.get<int64_t>() > 10000) {
      throw InputError(Issue(m, "/repetitions", r, "expected an integer in [1, 10000]"));
    }
    m.repetitions = r.get<int>();
  }
  if (d.contains("seed0")) {
    const json& s = d["seed0"];
    if (!s.is_number_integer() || s.get<int64_t>() < 0) {
      throw InputError(Issue(m, "/seed0", s, "expected an integer >= 0"));
    }
    m.has_seed0 = true;
    m.seed0 = s.get<int64_t>();
  }
}

// The run count from the axes alone, before any run config is built: a matrix of a million
// points is refused at once instead of after minutes of validation. Saturates instead of
// overflowing (a hostile matrix of many long axes).
void CountRuns(Matrix& m) {
  std::string shape;
  int64_t points = 1;
  for (const auto& g : m.groups) {
    const int64_t n = static_cast<int64_t>(m.axes[g[0]].values.size());
    points = points > kMaxSweepRuns ? points : points * n;  // n <= the file's size: no overflow
    shape += (shape.empty() ? "" : " x ") + std::to_string(n);
  }
  m.points = points;
  if (m.runs() > kMaxSweepRuns) {
    const std::string count = points > kMaxSweepRuns ? "more than " + std::to_string(kMaxSweepRuns) + " points"
                                                     : std::to_string(points) + " points";
    throw InputError(m.file.string() + ": /axes = " + shape + " values crossed, " + count + " x " +
                     std::to_string(m.repetitions) + " repetition(s); expected at most " +
                     std::to_string(kMaxSweepRuns) + " runs per matrix (split it into several)");
  }
}

}  // namespace

std::string Issue(const Matrix& m, const std::string& pointer, const json& value, const std::string& allowed) {
  return m.file.string() + ": " + pointer + " = " + config::ValueText(value) + "; " + allowed;
}

Matrix ReadMatrix(const fs::path& file) {
  Matrix m;
  m.file = file;
  CheckInputFile(file, kMaxJsonFileBytes, "a matrix file");
  m.dir = fs::absolute(file).parent_path();
  const json d = config::ReadJsonObjectFile(file);  // the config loader's file:line errors
  m.definition = d;
  ReadHeader(m, d);
  ReadAxes(m, d);
  ReadGroups(m, d);
  ReadRepetitions(m, d);
  CountRuns(m);
  return m;
}

}  // namespace clothmpc::sweep
