// effect/shear: in-plane shear stiffness as springs on both diagonals of every quad (the
// shear springs of mass-spring cloth, Provot 1995): for a diagonal (a, b) with rest length L0
// (from the reset state), d = x_a − x_b,
//   F_a = −k_s (|d| − L0) d/|d|,   F_b = −F_a,
// i.e. −∂E/∂x of E = ½ k_s Σ (|d| − L0)². A quad sheared by γ lengthens one diagonal and
// shortens the other; rigid motions feel nothing. On a square quad k_s is the membrane's shear
// rigidity G (force per width per radian, Kawabata's G): both give the quad ½ G a² γ².
//
// Where in the step: the host holds the force of a step's start over the whole step (docs/models.md
// "Effects"). For a spring that is the forward-Euler force, and a model that integrates the
// held force with position gain β (x += Ts v + β Ts² a: ½ exact, 21/40 for Bullet's 20
// symplectic substeps, 1 for the FEM's implicit Euler) multiplies the spring mode's
// phase-space area by 1 + (1 − β)(ω Ts)² every step: on Bullet's cloth without shear links,
// whose only shear resistance this is, 0.5 N/m grew the quads' shear to 49° within 6 s at
// Ts 20 ms. So the springs are evaluated at the step's predicted midpoint x + v Ts/2 (the
// midpoint rule: the held force is the mean force of the step to second order). The area
// factor is then 1 + (½ − β)(ω Ts)² <= 1 for every β >= ½, and the mode is stable while
// ω Ts < sqrt(2/β): Bullet 1.95, the FEM 1.41 (it was 2 for the FEM at the step's start, so
// its limit at Ts 20 ms fell from about 6 to 3 N/m, where its constraints hold the quads
// anyway). A state at rest feels exactly the spring force of its positions.
#include <cmath>
#include <vector>

#include "clothmpc/effects/cloth_geometry.h"
#include "clothmpc/effects/effect_base.h"

namespace clothmpc::effects {
namespace {

// The entry's options; the Param() ones are the learnable parameters, in this order.
sdk::OptionTable Options() {
  return EffectOptions("effect/shear",
                       "Shear springs on both diagonals of every quad, F = -k_s (|d| - L0) d/|d|, "
                       "rest lengths from reset, d at the step's predicted midpoint x + v Ts/2 "
                       "(stable for a force held over the step). Default: no stiffness.")
      .Number("shear_stiffness_n_per_m", 0.0, "N/m", "k_s, stiffness of each diagonal spring")
      .Min(0).Max(1000000.0).Param();
}

class Shear final : public KitEffect<Options, CLOTHMPC_EFFECT_FORCE> {
 public:
  Shear(const nlohmann::json& entry, const sdk::Context& context)
      : KitEffect(entry),
        half_step_s_(0.5 * context.ts_s) {}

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
      throw sdk::Error(name() + ": force before reset (the rest lengths come from the initial "
                                "state)");
    }
    const double k = param(0);
    if (k == 0.0) return;
    for (const Spring& s : springs_) {
      // The diagonal at the step's predicted midpoint (see the top of the file).
      const Eigen::Vector3d d = Position(cloth.state, n, s.a) - Position(cloth.state, n, s.b) +
                                half_step_s_ * (Velocity(cloth.state, n, s.a) - Velocity(cloth.state, n, s.b));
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
  double half_step_s_ = 0;  // Ts/2 of the host's context [s]: where in the step the springs are evaluated
};

}  // namespace
}  // namespace clothmpc::effects

CLOTHMPC_EXPORT_KIT_EFFECT(clothmpc::effects::Shear, "0.1.0",
    "shear springs on the diagonals of every quad")
