#include "wam_kinematics.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/SVD>

namespace clothmpc::wam {

Vector7d StartPosture() {
  return (Vector7d() << -1.5675, 0.1294, 0.0013, 2.0328, -0.0175, 1.0006, 0.0012).finished();
}

namespace {

// Standard DH: Rz(θ) Tz(d) Tx(a) Rx(α).
Eigen::Isometry3d Dh(double theta, double d, double a, double alpha) {
  const double ct = std::cos(theta), st = std::sin(theta);
  const double ca = std::cos(alpha), sa = std::sin(alpha);
  Eigen::Matrix4d T;
  T << ct, -st * ca, st * sa, a * ct,  //
      st, ct * ca, -ct * sa, a * st,   //
      0, sa, ca, d,                    //
      0, 0, 0, 1;
  return Eigen::Isometry3d(T);
}

}  // namespace

Eigen::Vector3d RotationError(const Eigen::Matrix3d& R_target, const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R_target * R.transpose());
  return aa.angle() * aa.axis();
}

Eigen::Matrix3d RotationFromRpy(const Eigen::Vector3d& rpy) {
  return (Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

WamKinematics::WamKinematics(const WamGeometry& geometry) : geometry_(geometry) {
  for (int i = 0; i < kNumJoints; ++i) {
    if (!(geometry_.lower_rad[i] < geometry_.upper_rad[i])) {
      throw std::invalid_argument("joint " + std::to_string(i + 1) + ": lower limit " +
                                  std::to_string(geometry_.lower_rad[i]) +
                                  " rad is not below the upper limit " +
                                  std::to_string(geometry_.upper_rad[i]) + " rad");
    }
  }
}

Eigen::Isometry3d WamKinematics::FrameInWorld(const Vector7d& q, int i) const {
  Eigen::Isometry3d X = geometry_.X_WB;
  for (int j = 0; j < i; ++j) {
    X = X * Dh(q[j] + geometry_.theta_offset_rad[j], geometry_.d_m[j], geometry_.a_m[j],
               geometry_.alpha_rad[j]);
  }
  return X;
}

Eigen::Isometry3d WamKinematics::Fk(const Vector7d& q) const {
  return FrameInWorld(q, kNumJoints) * geometry_.X_FT;
}

Jacobian WamKinematics::GeometricJacobian(const Vector7d& q) const {
  // Column i: joint i+1 turns about z of DH frame i, through that frame's origin.
  std::array<Eigen::Isometry3d, kNumJoints + 1> frames;
  frames[0] = geometry_.X_WB;
  for (int j = 0; j < kNumJoints; ++j) {
    frames[j + 1] = frames[j] * Dh(q[j] + geometry_.theta_offset_rad[j], geometry_.d_m[j],
                                   geometry_.a_m[j], geometry_.alpha_rad[j]);
  }
  const Eigen::Vector3d p_T = (frames[kNumJoints] * geometry_.X_FT).translation();
  Jacobian J;
  for (int i = 0; i < kNumJoints; ++i) {
    const Eigen::Vector3d z = frames[i].linear().col(2);
    J.block<3, 1>(0, i) = z.cross(p_T - frames[i].translation());
    J.block<3, 1>(3, i) = z;
  }
  return J;
}

bool WamKinematics::WithinLimits(const Vector7d& q) const {
  return (q.array() >= geometry_.lower_rad.array()).all() &&
         (q.array() <= geometry_.upper_rad.array()).all();
}

Vector7d WamKinematics::Clamp(const Vector7d& q) const {
  return q.cwiseMax(geometry_.lower_rad).cwiseMin(geometry_.upper_rad);
}

// Damped least squares with joint clamping (an active set over the joint limits):
//   e = [p_t - p; log(R_t R^T)],  dq = Σ_i σ_i / (σ_i² + λ²) v_i u_iᵀ e  (SVD of J),
//   λ² = damping² + |e|²/2  (Sugihara's error-dependent damping: short, safe steps far from
//   the target and near singularities, Gauss-Newton and fast convergence close to it),
// plus the posture term v_7 v_7ᵀ z, z = k_null (q_rest - q) + k_limit (push out of the limit
// margins), where v_7 spans the exact kernel of J (7 joints, 6 task rows), so it never
// disturbs the task and the iteration still converges to round-off. A joint at a limit that
// the step would push further out is locked (its column zeroed, the step recomputed, and the
// posture term dropped, since the kernel then contains the locked joint). The step is then
// shortened so that no free joint passes a limit (the one that binds lands exactly on it and
// is locked next time), so every iterate respects the limits.
IkResult WamKinematics::Ik(const Eigen::Isometry3d& target, const Vector7d& seed,
                           const Vector7d& rest, const IkOptions& o) const {
  const Vector7d& lo = geometry_.lower_rad;
  const Vector7d& hi = geometry_.upper_rad;
  IkResult r;
  Vector7d q = Clamp(seed);
  for (int it = 0;; ++it) {
    const Eigen::Isometry3d X = Fk(q);
    Eigen::Matrix<double, 6, 1> e;
    e.head<3>() = target.translation() - X.translation();
    e.tail<3>() = RotationError(target.linear(), X.linear());
    r.position_error_m = e.head<3>().norm();
    r.orientation_error_rad = e.tail<3>().norm();
    r.iterations = it;
    if (r.position_error_m <= o.position_tolerance_m &&
        r.orientation_error_rad <= o.orientation_tolerance_rad) {
      r.converged = true;
      break;
    }
    if (it >= o.max_iterations) break;
    const double lambda2 = o.damping * o.damping + 0.5 * e.squaredNorm();
    const Jacobian J = GeometricJacobian(q);
    Eigen::Matrix<bool, kNumJoints, 1> locked;
    locked.setConstant(false);
    Vector7d dq = Vector7d::Zero();
    for (int pass = 0; pass <= kNumJoints; ++pass) {
      Jacobian Jl = J;
      for (int j = 0; j < kNumJoints; ++j) {
        if (locked[j]) Jl.col(j).setZero();
      }
      const Eigen::JacobiSVD<Jacobian> svd(Jl, Eigen::ComputeFullU | Eigen::ComputeFullV);
      const auto& s = svd.singularValues();
      dq.setZero();
      for (int i = 0; i < s.size(); ++i) {
        dq += (s[i] / (s[i] * s[i] + lambda2)) * svd.matrixV().col(i) *
              svd.matrixU().col(i).dot(e);
      }
      if (!locked.any()) {
        Vector7d z = o.nullspace_gain * (rest - q);
        for (int j = 0; j < kNumJoints; ++j) {
          const double margin = o.limit_margin_fraction * (hi[j] - lo[j]);
          if (margin <= 0) continue;
          if (q[j] > hi[j] - margin) z[j] -= o.limit_gain * (q[j] - (hi[j] - margin));
          if (q[j] < lo[j] + margin) z[j] += o.limit_gain * ((lo[j] + margin) - q[j]);
        }
        const Vector7d v = svd.matrixV().col(kNumJoints - 1);
        dq += v * v.dot(z);
      }
      bool newly = false;
      for (int j = 0; j < kNumJoints; ++j) {
        if (locked[j]) continue;
        if ((q[j] >= hi[j] && dq[j] > 0) || (q[j] <= lo[j] && dq[j] < 0)) {
          locked[j] = true;
          newly = true;
        }
      }
      if (!newly) break;
    }
    for (int j = 0; j < kNumJoints; ++j) {
      if (locked[j]) dq[j] = 0.0;
    }
    const double biggest = dq.cwiseAbs().maxCoeff();
    if (biggest > o.max_step_rad) dq *= o.max_step_rad / biggest;
    // Shorten the step to the first limit a free joint would cross, and land on it exactly.
    double alpha = 1.0;
    int binding = -1;
    for (int j = 0; j < kNumJoints; ++j) {
      double room = HUGE_VAL;
      if (dq[j] > 0) room = (hi[j] - q[j]) / dq[j];
      if (dq[j] < 0) room = (lo[j] - q[j]) / dq[j];
      if (room < alpha) {
        alpha = room;
        binding = j;
      }
    }
    q = Clamp(q + alpha * dq);
    if (binding >= 0) q[binding] = dq[binding] > 0 ? hi[binding] : lo[binding];
  }
  r.q = q;
  return r;
}

}  // namespace clothmpc::wam
