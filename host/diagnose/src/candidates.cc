#include "clothmpc/diagnose/candidates.h"

#include <algorithm>
#include <fstream>
#include <set>

#include "clothmpc/common/error.h"
#include "clothmpc/common/input_file.h"
#include "clothmpc/sdk/abi.h"

namespace clothmpc::diagnose {
namespace {

using nlohmann::json;

class Checker {
 public:
  explicit Checker(std::filesystem::path file) : file_(std::move(file)) {}
  [[noreturn]] void Fail(const std::string& pointer, const json& value, const std::string& allowed) const {
    throw InputError(file_.string() + ": " + pointer + " = " + value.dump() + "; " + allowed);
  }
  void OnlyKeys(const json& obj, const std::string& at, const std::set<std::string>& keys) const {
    if (!obj.is_object()) Fail(at, obj, "expected an object");
    for (auto it = obj.begin(); it != obj.end(); ++it) {
      if (keys.count(it.key()) == 0) {
        std::string list;
        for (const std::string& k : keys) list += (list.empty() ? "" : ", ") + k;
        Fail(at + "/" + it.key(), it.value(), "unknown key; allowed keys: " + list);
      }
    }
  }
  double Number(const json& obj, const std::string& at, const char* key, double fallback, double lo, double hi) const {
    if (!obj.contains(key)) return fallback;
    const json& v = obj[key];
    if (!v.is_number() || v.get<double>() < lo || v.get<double>() > hi) {
      Fail(at + "/" + key, v, "expected a number in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    }
    return v.get<double>();
  }
  FreeParameter Param(const std::string& name, const json& p, const std::string& at, bool need_start) const {
    OnlyKeys(p, at, {"lower", "upper", "start", "relative_to", "stable_upper", "why"});
    FreeParameter f;
    f.name = name;
    if (p.contains("stable_upper")) {
      if (!p["stable_upper"].is_boolean()) Fail(at + "/stable_upper", p["stable_upper"], "expected true or false");
      f.stable_upper = p["stable_upper"].get<bool>();
    }
    if (p.contains("relative_to")) {
      const auto& known = KnownScales();
      if (!p["relative_to"].is_string() || std::find(known.begin(), known.end(), p["relative_to"].get<std::string>()) == known.end()) {
        std::string list;
        for (const std::string& k : known) list += (list.empty() ? "" : ", ") + k;
        Fail(at + "/relative_to", p["relative_to"], "expected one of " + list);
      }
      f.relative_to = p["relative_to"].get<std::string>();
    }
    for (const char* k : {"lower", "upper"}) {
      if (!p.contains(k) || !p[k].is_number()) Fail(at + "/" + k, p.value(k, json()), "expected a number");
    }
    f.lower = p["lower"].get<double>();
    f.upper = p["upper"].get<double>();
    if (!(f.lower < f.upper)) Fail(at + "/upper", p["upper"], "expected a number > lower = " + p["lower"].dump());
    f.start = p.contains("start") ? p["start"].get<double>() : f.lower;
    if (need_start && !p.contains("start")) Fail(at, p, "expected \"start\" too");
    if (!(f.start >= f.lower && f.start <= f.upper)) Fail(at + "/start", p["start"], "expected a number in [lower, upper]");
    return f;
  }

 private:
  std::filesystem::path file_;
};

}  // namespace

const std::vector<std::string>& KnownScales() {
  static const std::vector<std::string> s = {"cloth_mass_kg", "mass_per_area_kg_per_m2", "weight_per_width_n_per_m",
                                             "width_per_weight_m_per_n", "plate_bending_n_per_m"};
  return s;
}

double ClothScales::Of(const std::string& relative_to) const {
  constexpr double g = 9.81;
  if (relative_to.empty()) return 1.0;
  if (relative_to == "cloth_mass_kg") return mass_kg;
  if (relative_to == "mass_per_area_kg_per_m2") return mass_kg / (width_m * width_m);
  if (relative_to == "weight_per_width_n_per_m") return mass_kg * g / width_m;
  if (relative_to == "width_per_weight_m_per_n") return width_m / (mass_kg * g);
  if (relative_to == "plate_bending_n_per_m") return mass_kg * g / width_m * cells * cells;
  throw InputError("relative_to " + relative_to + ": not a cloth quantity");
}

Library Scaled(const Library& lib, const ClothScales& scales) {
  Library out = lib;
  auto scale = [&](FreeParameter& p) {
    const double k = scales.Of(p.relative_to);
    p.lower *= k, p.upper *= k, p.start *= k;
  };
  for (Candidate& c : out.candidates) {
    for (FreeParameter& p : c.params) scale(p);
  }
  for (FreeParameter& p : out.model_parameters) scale(p);
  return out;
}

const std::vector<std::string>& KnownFeatures() {
  static const std::vector<std::string> f = {"lag", "grasp_residual", "velocity_correlation", "frequency", "damping",
                                             "vertical", "normal", "along_rows", "uniform_offset", "static_offset",
                                             "grows_with_distance", "hem", "acceleration_phase"};
  return f;
}

namespace {

// /settings: the decision's thresholds, each in its range.
void ReadSettings(const Checker& c, const json& s, DecisionSettings& d) {
  c.OnlyKeys(s, "/settings", {"alpha", "min_relative_improvement", "min_gap_fraction", "complexity_penalty",
                              "tie_tolerance", "lag_tie_tolerance", "max_evaluations"});
  d.alpha = c.Number(s, "/settings", "alpha", d.alpha, 1e-6, 0.5);
  d.min_relative_improvement = c.Number(s, "/settings", "min_relative_improvement", d.min_relative_improvement, 0, 1);
  d.min_gap_fraction = c.Number(s, "/settings", "min_gap_fraction", d.min_gap_fraction, 0, 1);
  d.complexity_penalty = c.Number(s, "/settings", "complexity_penalty", d.complexity_penalty, 0, 10);
  d.tie_tolerance = c.Number(s, "/settings", "tie_tolerance", d.tie_tolerance, 0, 10);
  d.lag_tie_tolerance = c.Number(s, "/settings", "lag_tie_tolerance", d.lag_tie_tolerance, 0, 10);
  d.max_evaluations = static_cast<long>(c.Number(s, "/settings", "max_evaluations", static_cast<double>(d.max_evaluations), 5, 1e6));
}

// One candidate effect of /candidates (at: its pointer): a registered effect plug-in named once,
// its fitted parameters (keys of the plug-in's schema with bounds and start), fixed keys and the
// features it predicts.
Candidate ReadCandidate(const Checker& c, const loader::Registry& registry, const json& e, const std::string& at,
                        std::set<std::string>& seen) {
  c.OnlyKeys(e, at, {"plugin", "label", "parameters", "fixed", "predicts", "physics"});
  Candidate cand;
  if (!e.contains("plugin") || !e["plugin"].is_string()) c.Fail(at + "/plugin", e.value("plugin", json()), "expected \"effect/<name>\"");
  cand.plugin = e["plugin"].get<std::string>();
  const loader::Plugin* plugin = registry.Find(CLOTHMPC_KIND_EFFECT, cand.plugin);
  if (plugin == nullptr) c.Fail(at + "/plugin", e["plugin"], registry.KnownText(CLOTHMPC_KIND_EFFECT));
  if (!seen.insert(cand.plugin).second) c.Fail(at + "/plugin", e["plugin"], "expected each effect once");
  cand.label = e.value("label", cand.plugin);
  const json props = plugin->schema.value("properties", json::object());
  if (!e.contains("parameters") || !e["parameters"].is_object() || e["parameters"].empty()) {
    c.Fail(at + "/parameters", e.value("parameters", json()), "expected an object {name: {lower, upper, start}}");
  }
  for (auto it = e["parameters"].begin(); it != e["parameters"].end(); ++it) {
    if (!props.contains(it.key())) c.Fail(at + "/parameters/" + it.key(), it.value(), cand.plugin + " has no such key");
    cand.params.push_back(c.Param(it.key(), it.value(), at + "/parameters/" + it.key(), true));
  }
  if (e.contains("fixed")) {
    if (!e["fixed"].is_object()) c.Fail(at + "/fixed", e["fixed"], "expected an object of entry keys");
    for (auto it = e["fixed"].begin(); it != e["fixed"].end(); ++it) {
      if (!props.contains(it.key())) c.Fail(at + "/fixed/" + it.key(), it.value(), cand.plugin + " has no such key");
    }
    cand.fixed = e["fixed"];
  }
  if (e.contains("predicts")) {
    if (!e["predicts"].is_array()) c.Fail(at + "/predicts", e["predicts"], "expected an array of feature names");
    for (size_t k = 0; k < e["predicts"].size(); ++k) {
      const json& f = e["predicts"][k];
      const auto& known = KnownFeatures();
      if (!f.is_string() || std::find(known.begin(), known.end(), f.get<std::string>()) == known.end()) {
        std::string list;
        for (const std::string& s : known) list += (list.empty() ? "" : ", ") + s;
        c.Fail(at + "/predicts/" + std::to_string(k), f, "expected one of " + list);
      }
      cand.predicts.push_back(f.get<std::string>());
    }
  }
  return cand;
}

}  // namespace

Library LoadLibrary(const std::filesystem::path& file, const loader::Registry& registry) {
  Library lib;
  lib.file = file;
  std::string text;
  try {
    text = ReadInputFile(file, kMaxJsonFileBytes, "a JSON file");
  } catch (const InputError& e) {
    throw InputError(e.issues().front() + " (the candidate library, configs/diagnose/candidates.json)");
  }
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    throw InputError(file.string() + ": not valid JSON: " + e.what());
  }
  const Checker c(file);
  c.OnlyKeys(j, "", {"format", "description", "settings", "model_parameters", "refit_model", "refit_by_model", "candidates"});
  if (j.value("format", "") != "clothmpc-diagnose-candidates/1") {
    c.Fail("/format", j.value("format", json()), "expected \"clothmpc-diagnose-candidates/1\"");
  }
  if (j.contains("settings")) {
    const json& s = j["settings"];
    ReadSettings(c, s, lib.settings);
  }
  if (j.contains("model_parameters")) {
    const json& m = j["model_parameters"];
    if (!m.is_object()) c.Fail("/model_parameters", m, "expected an object {name: {lower, upper}}");
    for (auto it = m.begin(); it != m.end(); ++it) {
      lib.model_parameters.push_back(c.Param(it.key(), it.value(), "/model_parameters/" + it.key(), false));
    }
  }
  auto refit_list = [&](const json& r, const std::string& at) {
    if (!r.is_array()) c.Fail(at, r, "expected an array of names of /model_parameters");
    std::vector<std::string> names;
    for (size_t i = 0; i < r.size(); ++i) {
      const bool known = r[i].is_string() && std::any_of(lib.model_parameters.begin(), lib.model_parameters.end(),
                                                          [&](const FreeParameter& p) { return p.name == r[i].get<std::string>(); });
      if (!known) c.Fail(at + "/" + std::to_string(i), r[i], "expected a name of /model_parameters");
      names.push_back(r[i].get<std::string>());
    }
    return names;
  };
  if (j.contains("refit_model")) lib.refit_model = refit_list(j["refit_model"], "/refit_model");
  if (j.contains("refit_by_model")) {
    const json& r = j["refit_by_model"];
    if (!r.is_object()) c.Fail("/refit_by_model", r, "expected an object {\"model/<name>\": [parameter names]}");
    for (auto it = r.begin(); it != r.end(); ++it) {
      if (registry.Find(CLOTHMPC_KIND_MODEL, it.key()) == nullptr) {
        c.Fail("/refit_by_model/" + it.key(), it.value(), registry.KnownText(CLOTHMPC_KIND_MODEL));
      }
      lib.refit_by_model[it.key()] = refit_list(it.value(), "/refit_by_model/" + it.key());
    }
  }
  if (!j.contains("candidates") || !j["candidates"].is_array() || j["candidates"].empty()) {
    c.Fail("/candidates", j.value("candidates", json()), "expected a non-empty array of candidate effects");
  }
  std::set<std::string> seen;
  for (size_t i = 0; i < j["candidates"].size(); ++i) {
    const std::string at = "/candidates/" + std::to_string(i);
    lib.candidates.push_back(ReadCandidate(c, registry, j["candidates"][i], at, seen));
  }
  return lib;
}

}  // namespace clothmpc::diagnose
