// effect/wind: a steady, uniform wind w on the cloth, the quadratic normal-pressure law of a
// thin plate (Hoerner, Fluid-Dynamic Drag, 1965, ch. 3) with the velocity relative to the air:
//   F_i = −A_i ½ ρ C_d |v_n| v_n n_i,   v_n = (v_i − w)·n_i,
// so a still cloth is pushed along its normal with ½ ρ C_d A (w·n)|w·n| (the host's
// /disturbances/wind law) and a moving one also feels its own drag. w and C_d are parameters
// (so a fit can find the wind), ρ is fixed. Areas from the reset mesh, normals current. The wind
// blows in [t_start_s, t_end_s) of the model's time (0 at reset): the window of the experiment's
// /disturbances/wind, which the host hands to the SOM as this effect (docs/simulation.md).
#include <vector>

#include "clothmpc/effects/cloth_geometry.h"
#include "clothmpc/effects/effect_base.h"

namespace clothmpc::effects {
namespace {

// The entry's options; the Param() ones are the learnable parameters, in this order.
sdk::OptionTable Options() {
  return EffectOptions("effect/wind",
                       "A constant wind: F_i = -A_i 1/2 rho C_d |v_n| v_n n_i with v_n = (v_i - "
                       "w) . n_i. Default: no wind (w = 0) in still air with the flat plate's C_d "
                       "1.2, i.e. the quadratic drag of the cloth's own motion; drag_coefficient "
                       "0 switches it off.")
      .Number("velocity_x_m_per_s", 0.0, "m/s", "w_x, the wind (world)")
      .Min(-100).Max(100).Param()
      .Number("velocity_y_m_per_s", 0.0, "m/s", "w_y")
      .Min(-100).Max(100).Param()
      .Number("velocity_z_m_per_s", 0.0, "m/s", "w_z")
      .Min(-100).Max(100).Param()
      .Number("drag_coefficient", 1.2, "", "C_d of the cloth as a flat plate")
      .Min(0).Max(100).Param()
      .Number("air_density_kg_per_m3", 1.2, "kg/m^3", "rho (fixed, not a parameter)")
      .Min(0).Max(100)
      .Number("t_start_s", 0.0, "s", "the wind blows from this time of the model (0 at reset; fixed)")
      .Min(0).Max(1e9)
      .Number("t_end_s", 1e9, "s", "until this time (fixed; the default never ends)")
      .Min(0).Max(1e9);
}

class WindEffect final : public KitEffect<Options, CLOTHMPC_EFFECT_FORCE> {
 public:
  WindEffect(const nlohmann::json& entry, const sdk::Context& /*context*/)
      : KitEffect(entry),
        rho_(Setting("air_density_kg_per_m3")), t_start_s_(Setting("t_start_s")), t_end_s_(Setting("t_end_s")) {}

  void Reset(const clothmpc_cloth_view& initial) override { areas_.Reset(initial); }

  void Force(const clothmpc_cloth_view& cloth, double* force_N) override {
    const double c2 = 0.5 * rho_ * param(3);
    if (c2 == 0.0 || cloth.t_s < t_start_s_ || cloth.t_s >= t_end_s_) return;
    AddNormalPressure(cloth, areas_.For(cloth, name()),
                      Eigen::Vector3d(param(0), param(1), param(2)), 0.0, c2, force_N);
  }

 private:
  double rho_, t_start_s_, t_end_s_;
  RestAreas areas_;
};

}  // namespace
}  // namespace clothmpc::effects

CLOTHMPC_EXPORT_KIT_EFFECT(clothmpc::effects::WindEffect, "0.1.0",
    "a constant wind: normal-pressure drag with the velocity relative to the air")
