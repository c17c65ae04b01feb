// effect/actuation_delay: the grasped corners follow the command late, u_applied(t) =
// u_cmd(t − d), as a robot whose controller and servos lag its set-point (a pure transport
// delay, e^{−sd}). The command history is read back by linear interpolation between the
// commanded samples (times of the ends of the steps), so a whole number of steps k T_s is
// exact and a fraction of a step interpolates; before t = d the corners stay where the initial
// state has them (the robot had not moved).
#include "clothmpc/effects/effect_base.h"
#include "clothmpc/effects/time_history.h"

namespace clothmpc::effects {
namespace {

// The entry's options; the Param() ones are the learnable parameters, in this order.
sdk::OptionTable Options() {
  return EffectOptions("effect/actuation_delay",
                       "The grasped corners follow the command delayed by delay_s (linear "
                       "interpolation of the command history; whole steps exact). Default: no "
                       "delay.")
      .Number("delay_s", 0.0, "s", "d, the actuation delay; at most max_delay_s")
      .Min(0).Max(60).Param()
      .Number("max_delay_s", 1.0, "s",
              "the longest delay a fit may set (the command history kept), not a parameter")
      // At least 1 ns: a history of at least one sample (the schema states the same bound).
      .Min(1e-9).Max(60);
}

class ActuationDelay final : public EffectBase {
 public:
  ActuationDelay(const nlohmann::json& entry, const sdk::Context& /*context*/)
      : EffectBase(sdk::TableOf<Options>(), entry, CLOTHMPC_EFFECT_GRASP),
        max_delay_s_(Setting("max_delay_s")) {
    CheckParams("");
  }

  void Reset(const clothmpc_cloth_view& initial) override {
    const int n = initial.n_rows * initial.n_cols, ul = n - initial.n_cols, ur = n - 1;
    Eigen::VectorXd u(6);
    for (int a = 0; a < 3; ++a) {
      u[a] = initial.state[a * n + ul];
      u[3 + a] = initial.state[a * n + ur];
    }
    history_.Clear();
    history_.Push(0.0, u);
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
    history_.Push(t_s, u);
    const Eigen::VectorXd late = history_.At(t_s - param(0));
    applied = commanded;
    for (int a = 0; a < 3; ++a) {
      applied.left_W[a] = late[a];
      applied.right_W[a] = late[3 + a];
    }
    history_.DropBefore(t_s - max_delay_s_);
  }

 protected:
  void CheckParams(const std::string& where) const override {
    CheckAtMost(where, 0, "max_delay_s", max_delay_s_);
  }

 private:
  double max_delay_s_;
  TimeHistory history_;
  bool is_reset_ = false;
};

}  // namespace
}  // namespace clothmpc::effects

CLOTHMPC_EXPORT_KIT_EFFECT(clothmpc::effects::ActuationDelay, clothmpc::effects::Options, "0.1.0",
    "the grasped corners follow the command delayed by delay_s")
