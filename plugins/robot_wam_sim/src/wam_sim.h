// The simulated WAM behind robot/wam_sim: a Cartesian controller (each command is a desired TCP
// pose, solved by IK into joint targets) over second-order joint servos with velocity and
// acceleration (torque) limits, a safety layer (workspace box, reach, TCP speed) and scripted
// disturbances (the paper's Sec. V-E human push). No SDK and no JSON: the plug-in reads the
// config and adds the rigid piece; a ROS simulator node can link this directly.
#ifndef CLOTHMPC_WAM_SIM_WAM_SIM_H_
#define CLOTHMPC_WAM_SIM_WAM_SIM_H_

#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "wam_kinematics.h"

namespace clothmpc::wam {

/// Joint servo: q̈ = ωn² (q_target(t) − q) − 2 ζ ωn q̇, |q̈| <= max_acceleration (the torque
/// limit), then the external disturbance, |q̇| <= max_velocity; semi-implicit Euler at
/// `substep_s`. q_target moves linearly from the previous joint target to the new one over
/// `command_duration_s` after each command (the authors' CartesianCommand duration, 10 ms).
struct ServoOptions {
  Vector7d natural_frequency_rad_s = Vector7d::Constant(9.0);
  Vector7d damping_ratio = Vector7d::Constant(1.0);
  Vector7d max_velocity_rad_s = (Vector7d() << 2.0, 2.0, 2.0, 2.0, 3.0, 3.0, 3.0).finished();
  Vector7d max_acceleration_rad_s2 =
      (Vector7d() << 10.0, 10.0, 10.0, 10.0, 20.0, 20.0, 20.0).finished();
  double substep_s = 0.002;
  double command_duration_s = 0.01;
};

/// What a command may ask for. Positions are the TCP's, in world.
struct SafetyOptions {
  Eigen::Vector3d box_min_m{-0.6, -0.85, 0.0};
  Eigen::Vector3d box_max_m{0.6, -0.1, 0.8};
  double max_reach_m = 0.85;            ///< |p_TCP − p_shoulder| (shoulder = base origin)
  double max_speed_m_s = 1.0;           ///< TCP speed implied by two consecutive commands
  double max_angular_speed_rad_s = 2.0;  ///< rotation rate implied by two consecutive commands
};

/// A scripted disturbance with a raised-cosine profile s(t) = (1 − cos(2π (t − t_start) / T)) / 2
/// on [t_start, t_start + T] (peak 1 at the middle), 0 elsewhere.
struct Push {
  enum class Kind { kJoint, kTcp };
  Kind kind = Kind::kJoint;
  double t_start_s = 0.0;
  double duration_s = 0.0;
  Vector7d joint_acceleration_rad_s2 = Vector7d::Zero();  ///< kJoint: added to q̈ × s(t)
  Eigen::Vector3d displacement_m = Eigen::Vector3d::Zero();  ///< kTcp: added to p_TCP × s(t)
  double Profile(double t_s) const;
};

struct WamSimOptions {
  WamGeometry geometry;
  IkOptions ik;
  Vector7d rest_rad = StartPosture();  ///< null-space posture target and the IK seed of Reset
  ServoOptions servo;
  SafetyOptions safety;
  std::vector<Push> pushes;
  /// Period between commands [s] used for the speed limit when two commands carry the same
  /// t_s (the first command after Reset); <= 0: substep_s.
  double nominal_period_s = 0.0;
};

/// What happened to one command.
struct CommandOutcome {
  bool speed_clipped = false;
  bool workspace_clipped = false;
  bool ik_failed = false;  ///< the joints kept the previous target
  Eigen::Isometry3d sent = Eigen::Isometry3d::Identity();  ///< the pose given to the IK
  IkResult ik;
  bool clipped() const { return speed_clipped || workspace_clipped || ik_failed; }
};

/// Statistics of the IK calls made by Command.
struct IkStats {
  long calls = 0;
  long iterations_sum = 0;
  int iterations_max = 0;
  double mean() const { return calls > 0 ? static_cast<double>(iterations_sum) / calls : 0.0; }
};

class WamSim {
 public:
  /// @throws std::invalid_argument for inconsistent options (limits, box, gains).
  explicit WamSim(const WamSimOptions& options);

  /// Solves the IK of `X_WT` from the rest posture and starts there at rest, at time t_s.
  /// @throws std::runtime_error (one line: the pose, the residual) when the pose is outside
  /// the workspace or the IK does not converge.
  void Reset(const Eigen::Isometry3d& X_WT, double t_s);
  /// Clips the desired pose (speed relative to the last command sent, then the workspace box
  /// and reach), solves the IK seeded with the previous joint target and makes it the new
  /// target. A pose the IK cannot reach keeps the previous target. @pre Reset was called.
  CommandOutcome Command(const Eigen::Isometry3d& X_WT_desired, double t_s);
  /// Integrates the servos (and the pushes) for dt_s >= 0.
  void Advance(double dt_s);

  /// The actual TCP pose: FK(q) plus the TCP pushes active at t_s().
  Eigen::Isometry3d ActualTcp() const;
  const Vector7d& q() const { return q_; }
  const Vector7d& qd() const { return qd_; }
  const Vector7d& q_target() const { return q_to_; }
  double t_s() const { return t_; }
  int clipped_total() const { return clipped_total_; }
  int speed_clips() const { return speed_clips_; }
  int workspace_clips() const { return workspace_clips_; }
  int ik_failures() const { return ik_failures_; }
  const IkStats& ik_stats() const { return ik_stats_; }
  const WamKinematics& kinematics() const { return kin_; }
  const WamSimOptions& options() const { return options_; }

  /// True when p (world) is inside the box and the reach (with `slack_m`).
  bool InWorkspace(const Eigen::Vector3d& p_W, double slack_m = 0.0) const;
  /// Projects p into the intersection of the box and the reach sphere.
  Eigen::Vector3d ProjectToWorkspace(const Eigen::Vector3d& p_W) const;

 private:
  void Substep(double h);
  Vector7d TargetAt(double t_s) const;

  WamSimOptions options_;
  WamKinematics kin_;
  bool reset_ = false;
  double t_ = 0.0;
  Vector7d q_ = Vector7d::Zero();
  Vector7d qd_ = Vector7d::Zero();
  Vector7d q_from_ = Vector7d::Zero();  // joint target before the last command
  Vector7d q_to_ = Vector7d::Zero();    // joint target of the last command
  double t_command_ = 0.0;              // when the last accepted command arrived
  Eigen::Isometry3d last_sent_ = Eigen::Isometry3d::Identity();
  double last_sent_t_ = 0.0;
  int clipped_total_ = 0;
  int speed_clips_ = 0;
  int workspace_clips_ = 0;
  int ik_failures_ = 0;
  IkStats ik_stats_;
};

}  // namespace clothmpc::wam

#endif  // CLOTHMPC_WAM_SIM_WAM_SIM_H_
