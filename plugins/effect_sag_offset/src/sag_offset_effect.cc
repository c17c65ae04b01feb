// effect/sag_offset: an extra vertical acceleration Δg on every node's mass, F_i = −m_i Δg ẑ,
// with m_i = M / N (M the cloth's mass): the gravity a model gets wrong (a wrong g or δ, the
// buoyancy and mean air load of a light cloth). Δg > 0 makes the cloth heavier. The mass is
// the entry's cloth_mass_kg, else the host's context; it is needed only for Δg ≠ 0.
#include "clothmpc/effects/effect_base.h"

namespace clothmpc::effects {
namespace {

// The entry's options; the Param() ones are the learnable parameters, in this order.
sdk::OptionTable Options() {
  return EffectOptions("effect/sag_offset",
                       "An extra vertical acceleration on every node's mass: F_i = -(M / N) "
                       "delta_g z. Default: no offset.")
      .Number("delta_g_m_per_s2", 0.0, "m/s^2",
              "delta_g, the extra downward acceleration (negative: lighter)")
      .Min(-50).Max(50).Param()
      .Number("cloth_mass_kg", 0.0, "kg",
              "M, the cloth's mass (the models' own mass: FEM rho x area; linear_com N x "
              "mass_kg); 0 = the host's, needed when delta_g is not 0; not a parameter")
      .Min(0).Max(1000);
}

class SagOffset final : public KitEffect<Options, CLOTHMPC_EFFECT_FORCE> {
 public:
  SagOffset(const nlohmann::json& entry, const sdk::Context& context)
      : KitEffect(entry),
        mass_kg_(ClothMass(context)) {
    CheckParams("");
  }

  void Force(const clothmpc_cloth_view& cloth, double* force_N) override {
    if (param(0) == 0.0) return;
    const int n = cloth.n_rows * cloth.n_cols;
    const double per_node = mass_kg_ / n * param(0);
    for (int k = 0; k < n; ++k) force_N[2 * n + k] -= per_node;
  }

 protected:
  void CheckParams(const std::string& where) const override {
    CheckMassKnown(where, 0, mass_kg_);
  }

 private:
  double mass_kg_;
};

}  // namespace
}  // namespace clothmpc::effects

CLOTHMPC_EXPORT_KIT_EFFECT(clothmpc::effects::SagOffset, "0.1.0",
    "an extra vertical acceleration of every node (a gravity offset)")
