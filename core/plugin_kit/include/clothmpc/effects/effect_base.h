// The part every effect/* plug-in shares: its options and parameters. The options are an SDK
// option table (clothmpc/sdk/options.h) from which the schema is generated; those marked
// Param() are the learnable parameters, numbers with a unit and an interval, read from the
// component entry under THEIR OWN NAME (so a fitted value can be written back into the config
// as is) and settable through set_params, both checked with one-line errors
// "effect/drag: /linear_n_s_per_m3 = -1; expected a number in [0, 1000000] [N s/m^3]".
//
// An effect plug-in states three things once: a function declaring its options (EffectOptions
// and its options; sdk::TableOf builds the table once), a class on KitEffect<Options, hooks>
// naming them and its hooks, and CLOTHMPC_EXPORT_KIT_EFFECT, which takes the plug-in's name and
// schema from the class's table.
#ifndef CLOTHMPC_EFFECTS_EFFECT_BASE_H_
#define CLOTHMPC_EFFECTS_EFFECT_BASE_H_

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "clothmpc/sdk/options.h"
#include "clothmpc/sdk/plugin.h"

namespace clothmpc::effects {

using sdk::NumberText;

/// The option table of an effect `name`: its messages carry the unit ("a number >= 0 [s]").
inline sdk::OptionTable EffectOptions(std::string name, std::string description) {
  return sdk::OptionTable(std::move(name), std::move(description)).Style({"", true, false});
}

/// Base of the effect plug-ins: reads the entry against the table (parameters and fixed
/// settings), holds the parameter values, implements the SDK's parameter calls.
class EffectBase : public sdk::Effect {
 public:
  /// `table` must outlive the effect (sdk::TableOf); `hooks` are the CLOTHMPC_EFFECT_* the class
  /// implements. @throws sdk::Error for an entry that is not an object, an unknown key or a
  /// bad value.
  EffectBase(const sdk::OptionTable& table, const nlohmann::json& entry, uint32_t hooks)
      : table_(table), entry_(table, entry), hooks_(hooks) {
    for (const sdk::Option& o : table_.options()) {
      if (!o.param) continue;
      params_.push_back(&o);
      values_.push_back(entry_.Number(o.name));
    }
  }

  uint32_t hooks() const final { return hooks_; }

  std::vector<std::string> ParamNames() const override {
    std::vector<std::string> names;
    for (const sdk::Option* p : params_) names.push_back(p->name);
    return names;
  }
  std::vector<double> GetParams() const override { return values_; }
  void SetParams(const std::vector<double>& values) override {
    for (size_t i = 0; i < params_.size(); ++i) {
      if (!params_[i]->InRange(values[i])) {
        throw sdk::Error(name() + ": set_params: " + params_[i]->name + " = " +
                         NumberText(values[i]) + "; expected " + table_.Expected(*params_[i]));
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
  const std::string& name() const { return table_.plugin_name(); }

  /// A fixed (non-learnable) number setting of the table, or its default when absent.
  double Setting(const std::string& key) const { return entry_.Number(key); }

  /// The cloth's mass: the entry's cloth_mass_kg when > 0, else the host's context (0 when
  /// unknown). @pre the table declares cloth_mass_kg.
  double ClothMass(const sdk::Context& context) const {
    const double given = Setting("cloth_mass_kg");
    return given > 0 ? given : context.cloth_mass_kg;
  }

  /// For CheckParams: refuses parameter `i` above the fixed setting `limit_key` = `limit` (a
  /// delay longer than the history kept), in the words of the parameter's own range.
  void CheckAtMost(const std::string& where, size_t i, const std::string& limit_key,
                   double limit) const {
    if (param(i) > limit) {
      const sdk::Option& p = *params_[i];
      throw sdk::Error(name() + ": " + where + p.name + " = " + NumberText(param(i)) +
                       "; expected a number in [" + NumberText(p.lo) + ", " + limit_key + " = " +
                       NumberText(limit) + "] [" + p.unit + "] (raise " + limit_key +
                       " to allow more)");
    }
  }
  /// For CheckParams: refuses a non-zero parameter `i` that acts through the cloth's mass
  /// when the mass is unknown (ClothMass() 0).
  void CheckMassKnown(const std::string& where, size_t i, double mass_kg) const {
    if (param(i) != 0.0 && !(mass_kg > 0)) {
      throw sdk::Error(name() + ": " + where + params_[i]->name + " = " + NumberText(param(i)) +
                       " needs the cloth's mass, which the host does not know; give "
                       "cloth_mass_kg > 0 [kg]");
    }
  }

 private:
  const sdk::OptionTable& table_;
  sdk::Entry entry_;
  uint32_t hooks_;
  std::vector<const sdk::Option*> params_;
  std::vector<double> values_;
};

/// EffectBase on the options `Declare` declares, with the hooks `Hooks` (CLOTHMPC_EFFECT_*):
/// an effect names both once, as its base class. Its constructor is KitEffect's own (`using
/// KitEffect::KitEffect;`) unless it reads settings of its own.
template <sdk::OptionTable (*Declare)(), uint32_t Hooks>
class KitEffect : public EffectBase {
 public:
  /// The plug-in's table: its name and schema for the descriptor.
  static const sdk::OptionTable& Table() { return sdk::TableOf<Declare>(); }

  KitEffect(const nlohmann::json& entry, const sdk::Context& /*context*/) : KitEffect(entry) {}

 protected:
  /// For a derived constructor: the entry read against Table().
  explicit KitEffect(const nlohmann::json& entry) : EffectBase(Table(), entry, Hooks) {}
};

}  // namespace clothmpc::effects

/// Exports the effect CLASS (on KitEffect): the plug-in's name and schema come from
/// CLASS::Table().
#define CLOTHMPC_EXPORT_KIT_EFFECT(CLASS, VERSION, SUMMARY)                              \
  CLOTHMPC_EXPORT_EFFECT(CLASS, CLASS::Table().plugin_name().c_str(), VERSION, SUMMARY, \
                         CLASS::Table().schema_text())

#endif  // CLOTHMPC_EFFECTS_EFFECT_BASE_H_
