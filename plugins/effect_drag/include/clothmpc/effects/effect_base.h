// The part every effect/* plug-in shares: its parameters. Each parameter is a number with a
// unit and an interval, read from the component entry under ITS OWN NAME (so a fitted value
// can be written back into the config as is) and settable through set_params, both checked
// with one-line errors "effect/drag: /linear_n_s_per_m3 = -1; expected a number >= 0 [N s/m^3]".
// The host validates the entry against the schema first; a plug-in may be created by a test
// or another host, so every value is checked again here.
#ifndef CLOTHMPC_EFFECTS_EFFECT_BASE_H_
#define CLOTHMPC_EFFECTS_EFFECT_BASE_H_

#include <cmath>
#include <cstdio>
#include <limits>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "clothmpc/sdk/plugin.h"

namespace clothmpc::effects {

/// Shortest text that reads back as `v` at 12 digits.
inline std::string NumberText(double v) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.12g", v);
  return buffer;
}

/// One learnable parameter: its name (with the unit suffix), unit text and interval.
struct ParamSpec {
  std::string name;
  std::string unit;  ///< e.g. "N s/m^3"; "" for dimensionless
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  double fallback = 0.0;  ///< the value when the entry omits it ("no effect" where it makes sense)

  /// "a number >= 0 [s]", "a number in [-50, 50] [m/s^2]".
  std::string Allowed() const {
    std::string s = "a number";
    if (std::isfinite(lo) && std::isfinite(hi)) {
      s += " in [" + NumberText(lo) + ", " + NumberText(hi) + "]";
    } else if (std::isfinite(lo)) {
      s += " >= " + NumberText(lo);
    } else if (std::isfinite(hi)) {
      s += " <= " + NumberText(hi);
    }
    return unit.empty() ? s : s + " [" + unit + "]";
  }
  bool Accepts(double v) const { return std::isfinite(v) && v >= lo && v <= hi; }
};

/// Base of the effect plug-ins: reads the entry's keys (parameters and fixed settings), holds
/// the parameter values, implements the SDK's parameter calls.
class EffectBase : public sdk::Effect {
 public:
  /// `settings` are the entry's other (fixed, non-learnable) keys.
  /// @throws sdk::Error for an entry that is not an object, an unknown key or a bad value.
  EffectBase(std::string name, const nlohmann::json& entry, std::vector<ParamSpec> specs,
             const std::set<std::string>& settings)
      : name_(std::move(name)), entry_(entry), specs_(std::move(specs)) {
    if (!entry_.is_object()) {
      throw sdk::Error(name_ + ": the component entry is " + entry_.dump() +
                       "; expected a JSON object");
    }
    std::set<std::string> known = settings;
    for (const ParamSpec& p : specs_) known.insert(p.name);
    for (auto it = entry_.begin(); it != entry_.end(); ++it) {
      if (it.key() == "plugin" || known.count(it.key()) != 0) continue;
      std::string list;
      for (const std::string& k : known) list += (list.empty() ? "" : ", ") + k;
      throw sdk::Error(name_ + ": /" + it.key() + " is not a known key; known: " + list);
    }
    for (const ParamSpec& p : specs_) {
      values_.push_back(p.fallback);
      if (!entry_.contains(p.name)) continue;
      const nlohmann::json& v = entry_[p.name];
      if (!v.is_number() || !p.Accepts(v.get<double>())) {
        throw sdk::Error(name_ + ": /" + p.name + " = " + v.dump() + "; expected " + p.Allowed());
      }
      values_.back() = v.get<double>();
    }
  }

  std::vector<std::string> ParamNames() const override {
    std::vector<std::string> names;
    for (const ParamSpec& p : specs_) names.push_back(p.name);
    return names;
  }
  std::vector<double> GetParams() const override { return values_; }
  void SetParams(const std::vector<double>& values) override {
    for (size_t i = 0; i < specs_.size(); ++i) {
      if (!specs_[i].Accepts(values[i])) {
        throw sdk::Error(name_ + ": set_params: " + specs_[i].name + " = " +
                         NumberText(values[i]) + "; expected " + specs_[i].Allowed());
      }
    }
    const std::vector<double> old = values_;
    values_ = values;
    try {
      CheckParams("set_params: ");
    } catch (...) {
      values_ = old;
      throw;
    }
  }

 protected:
  /// Cross-checks of the parameter values (e.g. a delay within the history kept); throws
  /// sdk::Error whose message starts with `where`. Called by SetParams; derived constructors
  /// call it once their settings are read.
  virtual void CheckParams(const std::string& /*where*/) const {}

  double param(size_t i) const { return values_[i]; }
  const std::string& name() const { return name_; }

  /// A fixed setting: a number in [lo, hi] with its unit, or `fallback` when absent.
  double Setting(const std::string& key, double fallback, double lo, double hi,
                 const std::string& unit) const {
    const ParamSpec spec{key, unit, lo, hi, fallback};
    if (!entry_.contains(key)) return fallback;
    const nlohmann::json& v = entry_[key];
    if (!v.is_number() || !spec.Accepts(v.get<double>())) {
      throw sdk::Error(name_ + ": /" + key + " = " + v.dump() + "; expected " + spec.Allowed());
    }
    return v.get<double>();
  }

  /// The cloth's mass: the entry's cloth_mass_kg when > 0, else the host's context (0 when
  /// unknown).
  double ClothMass(const sdk::Context& context) const {
    const double given = Setting("cloth_mass_kg", 0.0, 0.0, 1e3, "kg");
    return given > 0 ? given : context.cloth_mass_kg;
  }

 private:
  std::string name_;
  nlohmann::json entry_;
  std::vector<ParamSpec> specs_;
  std::vector<double> values_;
};

}  // namespace clothmpc::effects

#endif  // CLOTHMPC_EFFECTS_EFFECT_BASE_H_
