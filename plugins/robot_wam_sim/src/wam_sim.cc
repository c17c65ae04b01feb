#include "wam_sim.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

namespace clothmpc::wam {
namespace {

std::string PoseText(const Eigen::Isometry3d& X) {
  const Eigen::Quaterniond q(X.linear());
  const Eigen::Vector3d& p = X.translation();
  char buffer[200];
  std::snprintf(buffer, sizeof(buffer), "p_W = (%.4f, %.4f, %.4f) m, q_xyzw = (%.4f, %.4f, %.4f, %.4f)",
                p.x(), p.y(), p.z(), q.x(), q.y(), q.z(), q.w());
  return buffer;
}

}  // namespace

double Push::Profile(double t) const {
  if (!(duration_s > 0) || t < t_start_s || t > t_start_s + duration_s) return 0.0;
  return 0.5 * (1.0 - std::cos(2.0 * M_PI * (t - t_start_s) / duration_s));
}

WamSim::WamSim(const WamSimOptions& options) : options_(options), kin_(options.geometry) {
  const ServoOptions& s = options_.servo;
  for (int j = 0; j < kNumJoints; ++j) {
    if (!(s.natural_frequency_rad_s[j] > 0) || !(s.damping_ratio[j] > 0) ||
        !(s.max_velocity_rad_s[j] > 0) || !(s.max_acceleration_rad_s2[j] > 0)) {
      throw std::invalid_argument("joint " + std::to_string(j + 1) +
                                  ": servo gains and limits must be > 0");
    }
  }
  if (!(s.substep_s > 0)) throw std::invalid_argument("substep_s must be > 0");
  const SafetyOptions& w = options_.safety;
  for (int a = 0; a < 3; ++a) {
    if (!(w.box_min_m[a] < w.box_max_m[a])) {
      throw std::invalid_argument(
          "workspace box: min " + std::to_string(w.box_min_m[a]) + " m is not below max " +
          std::to_string(w.box_max_m[a]) + " m along " + std::string(1, "xyz"[a]));
    }
  }
  if (!kin_.WithinLimits(options_.rest_rad)) {
    throw std::invalid_argument("the rest posture is outside the joint limits");
  }
  // Before any reset the arm stands still at the rest posture.
  q_ = q_from_ = q_to_ = options_.rest_rad;
  last_sent_ = kin_.Fk(q_);
}

bool WamSim::InWorkspace(const Eigen::Vector3d& p, double slack) const {
  const SafetyOptions& w = options_.safety;
  const Eigen::Vector3d shoulder = options_.geometry.X_WB.translation();
  return (p.array() >= w.box_min_m.array() - slack).all() &&
         (p.array() <= w.box_max_m.array() + slack).all() &&
         (p - shoulder).norm() <= w.max_reach_m + slack;
}

Eigen::Vector3d WamSim::ProjectToWorkspace(const Eigen::Vector3d& p_in) const {
  // Alternating projections onto the two convex sets (box, ball) converge to a point of their
  // intersection; a few rounds are exact for every geometry met here.
  const SafetyOptions& w = options_.safety;
  const Eigen::Vector3d shoulder = options_.geometry.X_WB.translation();
  Eigen::Vector3d p = p_in;
  for (int round = 0; round < 50; ++round) {
    p = p.cwiseMax(w.box_min_m).cwiseMin(w.box_max_m);
    const Eigen::Vector3d r = p - shoulder;
    if (r.norm() <= w.max_reach_m) break;
    p = shoulder + r * (w.max_reach_m / r.norm());
    if (InWorkspace(p, 1e-12)) break;
  }
  return p;
}

void WamSim::Reset(const Eigen::Isometry3d& X_WT, double t_s) {
  const IkOptions& o = options_.ik;
  if (!X_WT.matrix().allFinite()) {
    throw std::runtime_error("reset: the initial TCP pose is not finite");
  }
  if (!InWorkspace(X_WT.translation())) {
    const SafetyOptions& w = options_.safety;
    char box[240];
    std::snprintf(box, sizeof(box),
                  "box [%.3g, %.3g] x [%.3g, %.3g] x [%.3g, %.3g] m, reach %.3g m from the "
                  "shoulder; distance %.3g m",
                  w.box_min_m.x(), w.box_max_m.x(), w.box_min_m.y(), w.box_max_m.y(),
                  w.box_min_m.z(), w.box_max_m.z(), w.max_reach_m,
                  (X_WT.translation() - options_.geometry.X_WB.translation()).norm());
    throw std::runtime_error("reset: the initial TCP pose " + PoseText(X_WT) +
                             " is outside the workspace (" + box + ")");
  }
  const IkResult ik = kin_.Ik(X_WT, options_.rest_rad, options_.rest_rad, o);
  if (!ik.converged) {
    char residual[200];
    std::snprintf(residual, sizeof(residual),
                  "IK residual %.3g m, %.3g rad after %d iterations from the rest posture "
                  "(tolerance %.3g m, %.3g rad)",
                  ik.position_error_m, ik.orientation_error_rad, ik.iterations,
                  o.position_tolerance_m, o.orientation_tolerance_rad);
    throw std::runtime_error("reset: the initial TCP pose " + PoseText(X_WT) +
                             " is unreachable: " + residual);
  }
  q_ = q_from_ = q_to_ = ik.q;
  qd_.setZero();
  t_ = t_command_ = last_sent_t_ = t_s;
  last_sent_ = X_WT;
  clipped_total_ = speed_clips_ = workspace_clips_ = ik_failures_ = 0;
  ik_stats_ = IkStats();
  reset_ = true;
}

CommandOutcome WamSim::Command(const Eigen::Isometry3d& X_in, double t_s) {
  if (!reset_) throw std::logic_error("command before reset");
  if (!X_in.matrix().allFinite()) throw std::runtime_error("command: the TCP pose is not finite");
  CommandOutcome out;
  Eigen::Isometry3d X = X_in;
  const SafetyOptions& w = options_.safety;

  // Speed implied by this command and the last one sent to the joints.
  double dt = t_s - last_sent_t_;
  if (!(dt > 1e-12)) {
    dt = options_.nominal_period_s > 0 ? options_.nominal_period_s : options_.servo.substep_s;
  }
  const Eigen::Vector3d dp = X.translation() - last_sent_.translation();
  const double max_dp = w.max_speed_m_s * dt;
  if (dp.norm() > max_dp * (1 + 1e-12)) {
    X.translation() = last_sent_.translation() + dp * (max_dp / dp.norm());
    out.speed_clipped = true;
  }
  const Eigen::Quaterniond q_last(last_sent_.linear());
  const Eigen::Quaterniond q_new(X.linear());
  const double angle = q_last.angularDistance(q_new);
  const double max_angle = w.max_angular_speed_rad_s * dt;
  if (angle > max_angle * (1 + 1e-12)) {
    X.linear() = q_last.slerp(max_angle / angle, q_new).toRotationMatrix();
    out.speed_clipped = true;
  }
  // Workspace: project into box ∩ reach (non-expansive: the speed limit still holds).
  if (!InWorkspace(X.translation())) {
    X.translation() = ProjectToWorkspace(X.translation());
    out.workspace_clipped = true;
  }
  out.sent = X;
  out.ik = kin_.Ik(X, q_to_, options_.rest_rad, options_.ik);
  ++ik_stats_.calls;
  ik_stats_.iterations_sum += out.ik.iterations;
  ik_stats_.iterations_max = std::max(ik_stats_.iterations_max, out.ik.iterations);
  if (!out.ik.converged) {
    out.ik_failed = true;
    ++ik_failures_;
  } else {
    q_from_ = TargetAt(t_);
    q_to_ = out.ik.q;
    t_command_ = t_;
    last_sent_ = X;
    last_sent_t_ = t_s;
  }
  if (out.speed_clipped) ++speed_clips_;
  if (out.workspace_clipped) ++workspace_clips_;
  if (out.clipped()) ++clipped_total_;
  return out;
}

Vector7d WamSim::TargetAt(double t) const {
  const double T = options_.servo.command_duration_s;
  if (!(T > 0)) return q_to_;
  const double s = std::clamp((t - t_command_) / T, 0.0, 1.0);
  return q_from_ + s * (q_to_ - q_from_);
}

void WamSim::Substep(double h) {
  const ServoOptions& s = options_.servo;
  const double t_mid = t_ + 0.5 * h;
  const Vector7d target = TargetAt(t_mid);
  Vector7d a_ext = Vector7d::Zero();
  for (const Push& p : options_.pushes) {
    if (p.kind == Push::Kind::kJoint) a_ext += p.Profile(t_mid) * p.joint_acceleration_rad_s2;
  }
  const Vector7d& lo = options_.geometry.lower_rad;
  const Vector7d& hi = options_.geometry.upper_rad;
  for (int j = 0; j < kNumJoints; ++j) {
    const double wn = s.natural_frequency_rad_s[j];
    double a = wn * wn * (target[j] - q_[j]) - 2.0 * s.damping_ratio[j] * wn * qd_[j];
    a = std::clamp(a, -s.max_acceleration_rad_s2[j], s.max_acceleration_rad_s2[j]) + a_ext[j];
    qd_[j] = std::clamp(qd_[j] + h * a, -s.max_velocity_rad_s[j], s.max_velocity_rad_s[j]);
    q_[j] += h * qd_[j];
    if (q_[j] > hi[j] || q_[j] < lo[j]) {  // the mechanical stop
      q_[j] = std::clamp(q_[j], lo[j], hi[j]);
      qd_[j] = 0.0;
    }
  }
  t_ += h;
}

void WamSim::Advance(double dt_s) {
  if (!reset_) throw std::logic_error("advance before reset");
  if (!(dt_s >= 0) || !std::isfinite(dt_s)) {
    throw std::invalid_argument("advance: dt_s = " + std::to_string(dt_s) + "; expected >= 0");
  }
  const double t_end = t_ + dt_s;
  const double h = options_.servo.substep_s;
  // Whole substeps, then the remainder (so any dt is exact and t_s() lands on t_end).
  const long n = static_cast<long>(std::floor(dt_s / h + 1e-9));
  for (long i = 0; i < n; ++i) Substep(h);
  const double rest = t_end - t_;
  if (rest > 1e-12) Substep(rest);
  t_ = t_end;
}

Eigen::Isometry3d WamSim::ActualTcp() const {
  Eigen::Isometry3d X = kin_.Fk(q_);
  for (const Push& p : options_.pushes) {
    if (p.kind == Push::Kind::kTcp) X.translation() += p.Profile(t_) * p.displacement_m;
  }
  return X;
}

}  // namespace clothmpc::wam
