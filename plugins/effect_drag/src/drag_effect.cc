// effect/drag: the air drag of a thin plate, normal to it (Hoerner, Fluid-Dynamic Drag, 1965,
// ch. 3; the normal-pressure model of cloth simulators, e.g. Bullet's F_TwoSidedLiftDrag
// without lift): on node i with unit normal n_i and area share A_i,
//   F_i = −A_i (c1 v_n + c2 |v_n| v_n) n_i,   v_n = (v_i − v_air)·n_i,   v_air = 0,
// c1 [N s/m³] a linear (viscous-like) term, c2 [N s²/m⁴] = ½ ρ C_d the quadratic pressure
// drag (½ 1.2 kg/m³ 1.2 = 0.72 for a flat plate in still air). The areas come from the reset
// (rest) mesh, the normals from the current one. The host holds the force of the step's start
// over the step (explicit Euler on the damping): it is stable while (c1 + c2|v_n|) Ts < 2 ρ_A
// and free of overshoot below ρ_A (ρ_A the cloth's mass per area, 0.2 kg/m² for the FEM SOM:
// c1 < 10 N s/m³ at Ts 20 ms; measured in effects_test: c1 20 overshoots, 4 does not).
#include <vector>

#include "clothmpc/effects/cloth_geometry.h"
#include "clothmpc/effects/effect_base.h"

namespace clothmpc::effects {
namespace {

// The entry's options; the Param() ones are the learnable parameters, in this order.
sdk::OptionTable Options() {
  return EffectOptions("effect/drag",
                       "Air drag along the cloth normal: F_i = -A_i (c1 v_n + c2 |v_n| v_n) n_i, "
                       "v_n = v_i . n_i (still air). The force of the step's start state is held "
                       "over the step (explicit): keep (c1 + c2 |v_n|) Ts below the cloth's mass "
                       "per area (FEM: rho) or it overshoots. Default: no effect.")
      .Number("linear_n_s_per_m3", 0.0, "N s/m^3",
              "c1, the linear term (force per area per normal speed)")
      .Min(0).Max(1000000.0).Param()
      .Number("quadratic_n_s2_per_m4", 0.0, "N s^2/m^4",
              "c2 = 1/2 rho C_d, the quadratic pressure drag (0.72 for a flat plate, C_d 1.2, "
              "in air)")
      .Min(0).Max(1000000.0).Param();
}

class DragEffect final : public KitEffect<Options, CLOTHMPC_EFFECT_FORCE> {
 public:
  using KitEffect::KitEffect;

  void Reset(const clothmpc_cloth_view& initial) override { areas_.Reset(initial); }

  void Force(const clothmpc_cloth_view& cloth, double* force_N) override {
    if (param(0) == 0.0 && param(1) == 0.0) return;
    AddNormalPressure(cloth, areas_.For(cloth, name()), Eigen::Vector3d::Zero(), param(0),
                      param(1), force_N);
  }

 private:
  RestAreas areas_;
};

}  // namespace
}  // namespace clothmpc::effects

CLOTHMPC_EXPORT_KIT_EFFECT(clothmpc::effects::DragEffect, "0.1.0",
    "air drag along the cloth normal, linear and quadratic in the normal speed")
