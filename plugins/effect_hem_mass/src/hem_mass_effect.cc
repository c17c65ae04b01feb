// effect/hem_mass: a heavier hem, extra mass m_h spread evenly over the bottom-row nodes, as
// the extra weight it adds: F_i = −(m_h / n_cols) g ẑ for each node of row 0. Only the gravity
// load is modelled: the force hook cannot change the model's mass matrix, so the hem's extra
// inertia (slower swing, M ẍ with the larger M) is not.
#include "clothmpc/effects/cloth_geometry.h"
#include "clothmpc/effects/effect_base.h"

namespace clothmpc::effects {
namespace {

constexpr const char* kName = "effect/hem_mass";

constexpr const char* kSchema = R"json({
  "type": "object",
  "description": "Extra mass on the bottom row (a hem) as an extra gravity load, F_i = -(m_h / n_cols) g z on each bottom-row node. Only the weight is modelled, not the inertia (the force hook cannot change the model's mass matrix). Default: no extra mass.",
  "properties": {
    "extra_mass_kg": {"type": "number", "minimum": 0, "maximum": 100, "default": 0.0, "unit": "kg",
      "description": "m_h, the extra mass of the whole bottom row"},
    "gravity_m_per_s2": {"type": "number", "minimum": 0, "maximum": 100, "default": 9.8, "unit": "m/s^2",
      "description": "g, along -z (the models' default 9.8); not a parameter"}
  }
})json";

class HemMass final : public EffectBase {
 public:
  HemMass(const nlohmann::json& entry, const sdk::Context& /*context*/)
      : EffectBase(kName, entry, {{"extra_mass_kg", "kg", 0.0, 100.0, 0.0}}, {"gravity_m_per_s2"}),
        g_(Setting("gravity_m_per_s2", 9.8, 0.0, 100.0, "m/s^2")) {}

  uint32_t hooks() const override { return CLOTHMPC_EFFECT_FORCE; }

  void Force(const clothmpc_cloth_view& cloth, double* force_N) override {
    if (param(0) == 0.0) return;
    const int n = cloth.n_rows * cloth.n_cols;
    const double per_node = param(0) / cloth.n_cols * g_;
    for (int c = 0; c < cloth.n_cols; ++c) force_N[2 * n + c] -= per_node;  // row 0, z
  }

 private:
  double g_;
};

}  // namespace
}  // namespace clothmpc::effects

CLOTHMPC_EXPORT_EFFECT(clothmpc::effects::HemMass, "effect/hem_mass", "0.1.0",
                       "extra mass on the bottom row, as an extra gravity load",
                       clothmpc::effects::kSchema)
