// effect/actuation_delay: the grasped corners follow the command late, u_applied(t) =
// u_cmd(t − d), as a robot whose controller and servos lag its set-point (a pure transport
// delay, e^{−sd}). The command history is read back by linear interpolation between the
// commanded samples (times of the ends of the steps), so a whole number of steps k T_s is
// exact and a fraction of a step interpolates; before t = d the corners stay where the initial
// state has them (the robot had not moved).
#include "clothmpc/effects/time_history.h"

namespace clothmpc::effects {
namespace {

constexpr DelayKeys kKeys{
    "delay_s", "d, the actuation delay; at most max_delay_s",
    "max_delay_s", "the longest delay a fit may set (the command history kept), not a parameter"};

// The entry's options; delay_s is the one learnable parameter.
sdk::OptionTable Options() {
  return DelayOptions("effect/actuation_delay",
                      "The grasped corners follow the command delayed by delay_s (linear "
                      "interpolation of the command history; whole steps exact). Default: no "
                      "delay.",
                      kKeys);
}

class ActuationDelay final : public DelayEffect<Options, CLOTHMPC_EFFECT_GRASP> {
 public:
  ActuationDelay(const nlohmann::json& entry, const sdk::Context& /*context*/)
      : DelayEffect(entry, kKeys) {}

  void Reset(const clothmpc_cloth_view& initial) override {
    const int n = initial.n_rows * initial.n_cols, ul = n - initial.n_cols, ur = n - 1;
    Eigen::VectorXd u(6);
    for (int a = 0; a < 3; ++a) {
      u[a] = initial.state[a * n + ul];
      u[3 + a] = initial.state[a * n + ur];
    }
    Restart(u);
    is_reset_ = true;
  }

  void TransformGrasp(const clothmpc_grasp& commanded, double t_s,
                      clothmpc_grasp& applied) override {
    if (!is_reset_) throw sdk::Error(name() + ": transform_grasp before reset");
    Eigen::VectorXd u(6);
    for (int a = 0; a < 3; ++a) {
      u[a] = commanded.left_W[a];
      u[3 + a] = commanded.right_W[a];
    }
    Record(t_s, u);
    const Eigen::VectorXd late = Late(t_s);
    applied = commanded;
    for (int a = 0; a < 3; ++a) {
      applied.left_W[a] = late[a];
      applied.right_W[a] = late[3 + a];
    }
  }

 private:
  bool is_reset_ = false;
};

}  // namespace
}  // namespace clothmpc::effects

CLOTHMPC_EXPORT_KIT_EFFECT(clothmpc::effects::ActuationDelay, "0.1.0",
    "the grasped corners follow the command delayed by delay_s")
