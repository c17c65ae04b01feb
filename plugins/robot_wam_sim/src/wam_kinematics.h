// Kinematics of the 7-DoF Barrett WAM (docs/method.md §9): standard Denavit-Hartenberg forward
// kinematics, the geometric Jacobian and a damped-least-squares inverse kinematics with joint
// limits and a null-space posture term. Eigen only: no SDK, no JSON, so that a ROS simulator
// node can link it as well as the robot/wam_sim plug-in.
#ifndef CLOTHMPC_WAM_SIM_WAM_KINEMATICS_H_
#define CLOTHMPC_WAM_SIM_WAM_KINEMATICS_H_

#include <array>
#include <cmath>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace clothmpc::wam {

constexpr int kNumJoints = 7;
using Vector7d = Eigen::Matrix<double, kNumJoints, 1>;
using Jacobian = Eigen::Matrix<double, 6, kNumJoints>;

/// The authors' start posture (the DMP target before each run; docs/method.md §2.3, §9) [rad].
Vector7d StartPosture();

/// The arm's geometry: standard DH per joint, i = 1..7, T_{i-1,i} = Rz(θ_i + offset_i) Tz(d_i)
/// Tx(a_i) Rx(α_i); the base pose in world and the flange -> TCP tool transform.
struct WamGeometry {
  std::array<double, kNumJoints> a_m{0, 0, 0.045, -0.045, 0, 0, 0};
  std::array<double, kNumJoints> alpha_rad{-M_PI / 2, M_PI / 2, -M_PI / 2, M_PI / 2,
                                           -M_PI / 2, M_PI / 2, 0};
  std::array<double, kNumJoints> d_m{0, 0, 0.55, 0, 0.30, 0, 0.06};  ///< d7 = flange distance
  std::array<double, kNumJoints> theta_offset_rad{0, 0, 0, 0, 0, 0, 0};
  /// Joint limits [rad] as commonly published for the 7-DoF WAM (docs/method.md §9).
  Vector7d lower_rad = (Vector7d() << -2.6, -2.0, -2.8, -0.9, -4.76, -1.6, -3.0).finished();
  Vector7d upper_rad = (Vector7d() << 2.6, 2.0, 2.8, 3.1, 1.24, 1.6, 3.0).finished();
  /// Pose of the robot base (DH frame 0) in world. Identity: world = robot base (abi.h).
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  /// Pose of the TCP in the flange frame (DH frame 7).
  Eigen::Isometry3d X_FT = Eigen::Isometry3d::Identity();
};

/// Options of the damped-least-squares IK.
struct IkOptions {
  double position_tolerance_m = 1e-9;    ///< converged when |p_target - p| <= this ...
  double orientation_tolerance_rad = 1e-9;  ///< ... and the rotation error angle <= this
  int max_iterations = 100;
  /// Base damping λ0 of the damped pseudo-inverse J^T (J J^T + λ² I)^-1, λ² = λ0² + |e|²/2
  /// (e: the 6-vector pose error, m and rad) [1].
  double damping = 1e-3;
  double max_step_rad = 0.2;    ///< largest joint change per iteration (trust region)
  double nullspace_gain = 0.1;  ///< per-iteration pull toward the rest posture, in the null space
  double limit_margin_fraction = 0.05;  ///< limit avoidance acts within this share of a range
  double limit_gain = 0.5;      ///< per-iteration push out of the margin, in the null space
};

struct IkResult {
  Vector7d q = Vector7d::Zero();
  bool converged = false;
  int iterations = 0;
  double position_error_m = 0.0;     ///< |p_target - p(q)|
  double orientation_error_rad = 0.0;  ///< angle of R_target R(q)^T
};

/// Forward kinematics, Jacobian and IK of one WAM. Immutable after construction; all methods
/// are const and thread-safe.
class WamKinematics {
 public:
  /// @throws std::invalid_argument when a lower limit is not below its upper limit.
  explicit WamKinematics(const WamGeometry& geometry = WamGeometry());

  const WamGeometry& geometry() const { return geometry_; }

  /// Pose of DH frame i (0 = base, 7 = flange) in world.
  Eigen::Isometry3d FrameInWorld(const Vector7d& q, int i) const;
  /// The TCP pose in world: X_WB T_01(q1) ... T_67(q7) X_FT.
  Eigen::Isometry3d Fk(const Vector7d& q) const;
  /// The 6x7 geometric Jacobian at the TCP, world frame: rows 0-2 the linear velocity of the
  /// TCP point [m/s per rad/s], rows 3-5 the angular velocity [rad/s per rad/s].
  Jacobian GeometricJacobian(const Vector7d& q) const;

  /// Solves FK(q) = target by damped least squares (see wam_kinematics.cc) from `seed`,
  /// pulling toward `rest` in the null space; every iterate is clamped to the joint limits.
  IkResult Ik(const Eigen::Isometry3d& target, const Vector7d& seed, const Vector7d& rest,
              const IkOptions& options) const;

  /// True when every joint is within its limits (inclusive).
  bool WithinLimits(const Vector7d& q) const;
  Vector7d Clamp(const Vector7d& q) const;

 private:
  WamGeometry geometry_;
};

/// The rotation error vector (angle * axis, world frame) that turns R into R_target.
Eigen::Vector3d RotationError(const Eigen::Matrix3d& R_target, const Eigen::Matrix3d& R);

/// R = Rz(yaw) Ry(pitch) Rx(roll), rpy = (roll, pitch, yaw) [rad].
Eigen::Matrix3d RotationFromRpy(const Eigen::Vector3d& rpy_rad);

}  // namespace clothmpc::wam

#endif  // CLOTHMPC_WAM_SIM_WAM_KINEMATICS_H_
