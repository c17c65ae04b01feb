// robot/wam_sim: the simulated Barrett WAM as a robot plug-in. Adapts WamSim (wam_sim.h) to the
// SDK: the desired TCP pose of each command goes through the safety clipping, the IK and the
// joint servos; the state reports the actual TCP (FK), the joints and the grasp of the rigid
// piece, mesh::CornersFromTcp(X_WT actual, width, tcp_offset_m) (docs/method.md §1.7).
#include <cmath>
#include <exception>
#include <string>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "clothmpc/mesh/frames.h"
#include "clothmpc/sdk/plugin.h"
#include "wam_sim.h"
#include "wam_sim_config.h"

namespace clothmpc::wam {
namespace {

constexpr const char* kSummary =
    "simulated 7-DoF Barrett WAM: DLS IK, second-order joint servos with limits, workspace and "
    "speed clipping, scripted pushes; the grasp is the rigid piece of the actual TCP";

// Runs `body`, prefixing any failure with the plug-in name (one line for the host).
template <class Body>
auto Prefixed(const char* what, Body&& body) -> decltype(body()) {
  try {
    return body();
  } catch (const sdk::Error&) {
    throw;
  } catch (const std::exception& e) {
    const std::string m = e.what();
    if (m.rfind(kPluginName, 0) == 0) throw sdk::Error(m);
    throw sdk::Error(std::string(kPluginName) + ": " + what + m);
  }
}

Eigen::Isometry3d FromPose(const clothmpc_pose& pose, const char* what) {
  const Eigen::Quaterniond q(pose.q_xyzw[3], pose.q_xyzw[0], pose.q_xyzw[1], pose.q_xyzw[2]);
  const double n = q.norm();
  if (!std::isfinite(n) || n < 1e-9 || !std::isfinite(pose.p_W[0]) ||
      !std::isfinite(pose.p_W[1]) || !std::isfinite(pose.p_W[2])) {
    throw sdk::Error(std::string(kPluginName) + ": " + what +
                     ": the TCP pose is not finite or its quaternion is zero");
  }
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = q.normalized().toRotationMatrix();
  X.translation() = Eigen::Vector3d(pose.p_W[0], pose.p_W[1], pose.p_W[2]);
  return X;
}

void CheckCommand(const clothmpc_robot_command& c, const char* what) {
  if (c.struct_size < sizeof(clothmpc_robot_command)) {
    throw sdk::Error(std::string(kPluginName) + ": " + what + ": command struct_size = " +
                     std::to_string(c.struct_size) + ", expected >= " +
                     std::to_string(sizeof(clothmpc_robot_command)));
  }
}

class WamSimRobot final : public sdk::Robot {
 public:
  /// Reads the entry (wam_sim_config.h) and the context (ts_s: the command period for the
  /// speed limit of the first command; cloth_width_m: the rigid piece's width).
  WamSimRobot(const nlohmann::json& config, const sdk::Context& context)
      : entry_(Prefixed("", [&] {
          EntryOptions e = ReadEntry(config);
          e.sim.nominal_period_s = context.ts_s;
          return e;
        })),
        sim_(Prefixed("", [&] { return WamSim(entry_.sim); })),
        width_m_(entry_.width_m > 0 ? entry_.width_m : context.cloth_width_m) {}

  void Reset(const clothmpc_robot_command& initial) override {
    CheckCommand(initial, "reset");
    const Eigen::Isometry3d X = FromPose(initial.X_WT, "reset");
    if (entry_.width_m <= 0 && !(width_m_ > 0)) {
      // Neither the config nor the context names the width: take the initial grasp's.
      const Eigen::Vector3d l(initial.grasp.left_W), r(initial.grasp.right_W);
      width_m_ = (r - l).norm();
      if (!(width_m_ > 1e-6)) {
        throw sdk::Error(std::string(kPluginName) +
                         ": reset: the rigid piece has no width (width_m = 0, no "
                         "cloth_width_m in the context, and the initial grasp corners "
                         "coincide); set width_m");
      }
    }
    Prefixed("", [&] { sim_.Reset(X, initial.t_s); });
  }

  void Command(const clothmpc_robot_command& command) override {
    CheckCommand(command, "command");
    const Eigen::Isometry3d X = FromPose(command.X_WT, "command");
    Prefixed("command: ", [&] { sim_.Command(X, command.t_s); });
  }

  void Advance(double dt_s) override {
    Prefixed("", [&] { sim_.Advance(dt_s); });
  }

  clothmpc_robot_state State() const override {
    clothmpc_robot_state s{};
    s.struct_size = sizeof(s);
    const Eigen::Isometry3d X = sim_.ActualTcp();
    s.X_WT.struct_size = sizeof(s.X_WT);
    const Eigen::Quaterniond q(X.linear());
    for (int i = 0; i < 3; ++i) s.X_WT.p_W[i] = X.translation()[i];
    s.X_WT.q_xyzw[0] = q.x();
    s.X_WT.q_xyzw[1] = q.y();
    s.X_WT.q_xyzw[2] = q.z();
    s.X_WT.q_xyzw[3] = q.w();
    const mesh::CornerPair c = mesh::CornersFromTcp(X, width_m_, entry_.tcp_offset_m);
    s.grasp.struct_size = sizeof(s.grasp);
    for (int i = 0; i < 3; ++i) {
      s.grasp.left_W[i] = c.left_W[i];
      s.grasp.right_W[i] = c.right_W[i];
    }
    for (int j = 0; j < kNumJoints; ++j) s.joints_rad[j] = sim_.q()[j];
    s.num_joints = kNumJoints;
    s.stale = 0;
    s.clipped_total = sim_.clipped_total();
    s.t_s = sim_.t_s();
    return s;
  }

 private:
  EntryOptions entry_;
  WamSim sim_;
  double width_m_ = 0.0;
};

}  // namespace
}  // namespace clothmpc::wam

CLOTHMPC_EXPORT_ROBOT(clothmpc::wam::WamSimRobot, "robot/wam_sim", "0.1.0",
                      clothmpc::wam::kSummary, clothmpc::wam::EntrySchema())
