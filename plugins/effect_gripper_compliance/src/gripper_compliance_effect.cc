// effect/gripper_compliance: the rigid piece and the gripper are springs of compliance c
// [m/N]; each upper corner carries half the cloth's weight and inertia, so it sits lower than
// commanded by c (m/2)(g + a_z) (Hooke, with the load of the vertical Newton equation
// m (g + a_z) shared by the two corners):
//   u_out,z = u_in,z − c (m/2)(g + a_z),   x, y unchanged,
// a_z the commanded vertical acceleration of that corner from the three latest commands
// (second divided difference, any step). The command before the first step is the initial
// corner position, held (a_z = 0 at the start). With c > 0 the static sag c m g / 2 appears at
// the first step. The mass is the entry's cloth_mass_kg, else the host's (needed for c > 0).
#include <array>

#include "clothmpc/effects/effect_base.h"

namespace clothmpc::effects {
namespace {

// The entry's options; the Param() ones are the learnable parameters, in this order.
sdk::OptionTable Options() {
  return EffectOptions("effect/gripper_compliance",
                       "The upper corners sag under the load they carry: z_out = z_in - c (m/2)(g "
                       "+ a_z), a_z the commanded vertical acceleration (finite differences of "
                       "the command); x, y unchanged. Default: rigid (c = 0).")
      .Number("compliance_m_per_n", 0.0, "m/N",
              "c, the vertical compliance of each corner's grasp")
      .Min(0).Max(1).Param()
      .Number("cloth_mass_kg", 0.0, "kg",
              "m, the cloth's mass; 0 = the host's, needed when c > 0; not a parameter")
      .Min(0).Max(1000)
      .Number("gravity_m_per_s2", 9.8, "m/s^2", "g; not a parameter")
      .Min(0).Max(100);
}

class GripperCompliance final : public KitEffect<Options, CLOTHMPC_EFFECT_GRASP> {
 public:
  GripperCompliance(const nlohmann::json& entry, const sdk::Context& context)
      : KitEffect(entry),
        mass_kg_(ClothMass(context)),
        g_(Setting("gravity_m_per_s2")) {
    CheckParams("");
  }

  void Reset(const clothmpc_cloth_view& initial) override {
    const int n = initial.n_rows * initial.n_cols;
    const std::array<double, 2> z0 = {initial.state[2 * n + n - initial.n_cols],
                                      initial.state[2 * n + n - 1]};
    // The robot held the corners before t = 0: a past sample at rest, one step before (its
    // spacing is taken from the first step).
    t_ = {0.0, 0.0};
    z_ = {z0, z0};
    is_reset_ = true;
    first_ = true;
  }

  void TransformGrasp(const clothmpc_grasp& commanded, double t_s,
                      clothmpc_grasp& applied) override {
    if (!is_reset_) throw sdk::Error(name() + ": transform_grasp before reset");
    applied = commanded;
    const std::array<double, 2> z = {commanded.left_W[2], commanded.right_W[2]};
    const double h2 = t_s - t_[1];
    if (!(h2 > 0)) throw sdk::Error(name() + ": transform_grasp: time did not advance");
    const double h1 = first_ ? h2 : t_[1] - t_[0];
    first_ = false;
    const double c = param(0);
    for (int i = 0; i < 2; ++i) {
      // Second divided difference: exact for a command quadratic in time.
      const double a = 2.0 * ((z[i] - z_[1][i]) / h2 - (z_[1][i] - z_[0][i]) / h1) / (h1 + h2);
      const double sag = c * 0.5 * mass_kg_ * (g_ + a);
      (i == 0 ? applied.left_W[2] : applied.right_W[2]) = z[i] - sag;
    }
    t_ = {t_[1], t_s};
    z_ = {z_[1], z};
  }

 protected:
  void CheckParams(const std::string& where) const override {
    CheckMassKnown(where, 0, mass_kg_);
  }

 private:
  double mass_kg_, g_;
  std::array<double, 2> t_{};
  std::array<std::array<double, 2>, 2> z_{};
  bool is_reset_ = false, first_ = true;
};

}  // namespace
}  // namespace clothmpc::effects

CLOTHMPC_EXPORT_KIT_EFFECT(clothmpc::effects::GripperCompliance, "0.1.0",
    "the upper corners sag under the cloth's weight and inertia")
