// effect/wind: a steady, uniform wind w on the cloth, the quadratic normal-pressure law of a
// thin plate (Hoerner, Fluid-Dynamic Drag, 1965, ch. 3) with the velocity relative to the air:
//   F_i = −A_i ½ ρ C_d |v_n| v_n n_i,   v_n = (v_i − w)·n_i,
// so a still cloth is pushed along its normal with ½ ρ C_d A (w·n)|w·n| (the host's
// /disturbances/wind law) and a moving one also feels its own drag. w and C_d are parameters
// (so a fit can find the wind), ρ is fixed. Areas from the reset mesh, normals current.
#include <vector>

#include "clothmpc/effects/cloth_geometry.h"
#include "clothmpc/effects/effect_base.h"

namespace clothmpc::effects {
namespace {

constexpr const char* kName = "effect/wind";

constexpr const char* kSchema = R"json({
  "type": "object",
  "description": "A constant wind: F_i = -A_i 1/2 rho C_d |v_n| v_n n_i with v_n = (v_i - w) . n_i. Default: no wind (w = 0) in still air with the flat plate's C_d 1.2, i.e. the quadratic drag of the cloth's own motion; drag_coefficient 0 switches it off.",
  "properties": {
    "velocity_x_m_per_s": {"type": "number", "minimum": -100, "maximum": 100, "default": 0.0, "unit": "m/s", "description": "w_x, the wind (world)"},
    "velocity_y_m_per_s": {"type": "number", "minimum": -100, "maximum": 100, "default": 0.0, "unit": "m/s", "description": "w_y"},
    "velocity_z_m_per_s": {"type": "number", "minimum": -100, "maximum": 100, "default": 0.0, "unit": "m/s", "description": "w_z"},
    "drag_coefficient": {"type": "number", "minimum": 0, "maximum": 100, "default": 1.2, "description": "C_d of the cloth as a flat plate"},
    "air_density_kg_per_m3": {"type": "number", "minimum": 0, "maximum": 100, "default": 1.2, "unit": "kg/m^3", "description": "rho (fixed, not a parameter)"}
  }
})json";

class WindEffect final : public EffectBase {
 public:
  WindEffect(const nlohmann::json& entry, const sdk::Context& /*context*/)
      : EffectBase(kName, entry,
                   {{"velocity_x_m_per_s", "m/s", -100, 100, 0.0},
                    {"velocity_y_m_per_s", "m/s", -100, 100, 0.0},
                    {"velocity_z_m_per_s", "m/s", -100, 100, 0.0},
                    {"drag_coefficient", "", 0, 100, 1.2}},
                   {"air_density_kg_per_m3"}),
        rho_(Setting("air_density_kg_per_m3", 1.2, 0, 100, "kg/m^3")) {}

  uint32_t hooks() const override { return CLOTHMPC_EFFECT_FORCE; }

  void Reset(const clothmpc_cloth_view& initial) override {
    areas_ = NodeAreas(initial.state, MeshOf(initial));
  }

  void Force(const clothmpc_cloth_view& cloth, double* force_N) override {
    if (areas_.size() != static_cast<size_t>(cloth.n_rows * cloth.n_cols)) {
      throw sdk::Error(std::string(kName) + ": force before reset (the node areas come from the "
                                            "initial state)");
    }
    const double c2 = 0.5 * rho_ * param(3);
    if (c2 == 0.0) return;
    AddNormalPressure(cloth, areas_, Eigen::Vector3d(param(0), param(1), param(2)), 0.0, c2,
                      force_N);
  }

 private:
  double rho_;
  std::vector<double> areas_;
};

}  // namespace
}  // namespace clothmpc::effects

CLOTHMPC_EXPORT_EFFECT(clothmpc::effects::WindEffect, "effect/wind", "0.1.0",
                       "a constant wind: normal-pressure drag with the velocity relative to the air",
                       clothmpc::effects::kSchema)
