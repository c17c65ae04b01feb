// effect/shear: in-plane shear stiffness as springs on both diagonals of every quad (the
// shear springs of mass-spring cloth, Provot 1995): for a diagonal (a, b) with rest length L0
// (from the reset state), d = x_a − x_b,
//   F_a = −k_s (|d| − L0) d/|d|,   F_b = −F_a,
// i.e. −∂E/∂x of E = ½ k_s Σ (|d| − L0)². A quad sheared by γ lengthens one diagonal and
// shortens the other; rigid motions feel nothing.
#include <cmath>
#include <vector>

#include "clothmpc/effects/cloth_geometry.h"
#include "clothmpc/effects/effect_base.h"

namespace clothmpc::effects {
namespace {

constexpr const char* kName = "effect/shear";

constexpr const char* kSchema = R"json({
  "type": "object",
  "description": "Shear springs on both diagonals of every quad, F = -k_s (|d| - L0) d/|d|, rest lengths from reset. Default: no stiffness.",
  "properties": {
    "shear_stiffness_n_per_m": {"type": "number", "minimum": 0, "maximum": 1e6, "default": 0.0, "unit": "N/m",
      "description": "k_s, stiffness of each diagonal spring"}
  }
})json";

class Shear final : public EffectBase {
 public:
  Shear(const nlohmann::json& entry, const sdk::Context& /*context*/)
      : EffectBase(kName, entry, {{"shear_stiffness_n_per_m", "N/m", 0.0, 1e6, 0.0}}, {}) {}

  uint32_t hooks() const override { return CLOTHMPC_EFFECT_FORCE; }

  void Reset(const clothmpc_cloth_view& initial) override {
    const Mesh m = MeshOf(initial);
    const int n = m.num_nodes();
    springs_.clear();
    for (int r = 0; r + 1 < m.n_rows; ++r) {
      for (int c = 0; c + 1 < m.n_cols; ++c) {
        for (auto [a, b] : {std::pair<int, int>{m.node(r, c), m.node(r + 1, c + 1)},
                            std::pair<int, int>{m.node(r, c + 1), m.node(r + 1, c)}}) {
          springs_.push_back(
              {a, b, (Position(initial.state, n, a) - Position(initial.state, n, b)).norm()});
        }
      }
    }
    nodes_ = n;
  }

  void Force(const clothmpc_cloth_view& cloth, double* force_N) override {
    const int n = cloth.n_rows * cloth.n_cols;
    if (n != nodes_) {
      throw sdk::Error(std::string(kName) + ": force before reset (the rest lengths come from "
                                            "the initial state)");
    }
    const double k = param(0);
    if (k == 0.0) return;
    for (const Spring& s : springs_) {
      const Eigen::Vector3d d = Position(cloth.state, n, s.a) - Position(cloth.state, n, s.b);
      const double len = d.norm();
      if (!(len > 1e-15)) continue;  // coincident nodes: no direction
      const Eigen::Vector3d F = -k * (len - s.rest) / len * d;
      Add(force_N, n, s.a, F);
      Add(force_N, n, s.b, -F);
    }
  }

 private:
  struct Spring {
    int a, b;
    double rest;
  };
  std::vector<Spring> springs_;
  int nodes_ = 0;
};

}  // namespace
}  // namespace clothmpc::effects

CLOTHMPC_EXPORT_EFFECT(clothmpc::effects::Shear, "effect/shear", "0.1.0",
                       "shear springs on the diagonals of every quad",
                       clothmpc::effects::kSchema)
