// robot/ideal: a perfect robot. The actual TCP is the desired one and the grasped corners are
// exactly where commanded, as in the paper's simulations (no Cartesian controller, no arm).
#include "clothmpc/sdk/options.h"
#include "clothmpc/sdk/plugin.h"

namespace {

class IdealRobot final : public clothmpc::sdk::Robot {
 public:
  IdealRobot(const nlohmann::json& /*config*/, const clothmpc::sdk::Context& /*context*/) {}
  void Reset(const clothmpc_robot_command& initial) override { Command(initial); }
  void Command(const clothmpc_robot_command& command) override {
    state_ = clothmpc_robot_state{};
    state_.X_WT = command.X_WT;
    state_.grasp = command.grasp;
    state_.num_joints = 0;
    state_.t_s = command.t_s;
  }
  void Advance(double dt_s) override { state_.t_s += dt_s; }
  clothmpc_robot_state State() const override { return state_; }

 private:
  clothmpc_robot_state state_{};
};

}  // namespace

CLOTHMPC_EXPORT_ROBOT(IdealRobot, "robot/ideal", "0.1.0",
                      "perfect tracking: actual TCP = desired, corners where commanded",
                      // No options; the entry is not read (any key passes, as it always has).
                      [] {
                        static const clothmpc::sdk::OptionTable table("robot/ideal");
                        return table.schema_text();
                      }())
