// effect/hem_mass: a heavier hem, extra mass m_h spread evenly over the bottom-row nodes as
// point masses with their weight *and* their inertia (the mass hook, ABI 1.3): the model adds
// m_h / n_cols to each bottom-row node's mass, so the hem swings as a heavier pendulum, not
// only as a heavier load. A weight without inertia (the force hook alone) lets the fit trade
// the hem for a sag offset; with the inertia the swing's dynamics tell them apart.
#include "clothmpc/effects/effect_base.h"

namespace clothmpc::effects {
namespace {

// The entry's options; the Param() ones are the learnable parameters, in this order.
sdk::OptionTable Options() {
  return EffectOptions("effect/hem_mass",
                       "Extra mass on the bottom row (a hem): m_h / n_cols more point mass on "
                       "each bottom-row node, with its weight and its inertia (the model's "
                       "gravity acts on it). Needs a model that takes node masses (model/fem_som, "
                       "model/bullet_som). Default: no extra mass.")
      .Number("extra_mass_kg", 0.0, "kg", "m_h, the extra mass of the whole bottom row")
      .Min(0).Max(100).Param();
}

class HemMass final : public KitEffect<Options, CLOTHMPC_EFFECT_MASS> {
 public:
  using KitEffect::KitEffect;

  void NodeMass(int /*n_rows*/, int n_cols, double* extra_kg) override {
    for (int c = 0; c < n_cols; ++c) extra_kg[c] += param(0) / n_cols;  // row 0
  }
};

}  // namespace
}  // namespace clothmpc::effects

CLOTHMPC_EXPORT_KIT_EFFECT(clothmpc::effects::HemMass, "0.2.0",
    "extra mass on the bottom row, with its weight and inertia")
