// Forward kinematics, Jacobian and IK of the WAM (wam_kinematics.h).
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "wam_kinematics.h"

namespace clothmpc::wam {
namespace {

// An independent product of DH matrices, built from Eigen's elementary transforms instead of
// the closed-form 4x4 of wam_kinematics.cc: Rz(θ) Tz(d) Tx(a) Rx(α) per joint.
Eigen::Isometry3d IndependentFk(const Vector7d& q) {
  const WamGeometry g;
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 7; ++i) {
    X = X * Eigen::AngleAxisd(q[i], Eigen::Vector3d::UnitZ()) *
        Eigen::Translation3d(0, 0, g.d_m[i]) * Eigen::Translation3d(g.a_m[i], 0, 0) *
        Eigen::AngleAxisd(g.alpha_rad[i], Eigen::Vector3d::UnitX());
  }
  return X;
}

Eigen::Matrix3d Ry(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()).toRotationMatrix(); }

// The straight posture q = 0 with joint `joint` (0-based) turned to `angle_rad`.
Vector7d OneJointTurned(int joint, double angle_rad) {
  Vector7d q = Vector7d::Zero();
  q[joint] = angle_rad;
  return q;
}

// X is the pose (p, R), to rounding.
void ExpectPose(const Eigen::Isometry3d& X, const Eigen::Vector3d& p, const Eigen::Matrix3d& R) {
  EXPECT_LT((X.translation() - p).norm(), 1e-15);
  EXPECT_LT((X.linear() - R).norm(), 1e-15);
}

TEST(WamKinematics, ZeroPostureIsTheArmStraightUp) {
  // q = 0: the six ±π/2 twists cancel (R = I), a3 = +0.045 and a4 = −0.045 cancel along x,
  // and the links stack along z: d3 + d5 + d7 = 0.55 + 0.30 + 0.06 = 0.91 m.
  ExpectPose(WamKinematics().Fk(Vector7d::Zero()), {0, 0, 0.91}, Eigen::Matrix3d::Identity());
}

TEST(WamKinematics, ShoulderPitchedNinetyDegreesLaysTheArmAlongX) {
  // Joint 2 turns about z1 = +y (Rx(−π/2) maps z to +y); q2 = π/2 rotates the straight arm
  // rigidly by Ry(π/2): the tip goes to (0.91, 0, 0) and R = Ry(π/2).
  ExpectPose(WamKinematics().Fk(OneJointTurned(1, M_PI / 2)), {0.91, 0, 0}, Ry(M_PI / 2));
}

TEST(WamKinematics, ElbowBentNinetyDegrees) {
  // Joint 4 turns about z3 = +y through the elbow (0.045, 0, 0.55). The rest of the arm,
  // (−0.045, 0, 0.36) from the elbow at q = 0, turns by Ry(π/2) into (0.36, 0, 0.045):
  // tip (0.405, 0, 0.595), R = Ry(π/2).
  const WamKinematics kin;
  const Vector7d q = OneJointTurned(3, M_PI / 2);
  ExpectPose(kin.Fk(q), {0.405, 0, 0.595}, Ry(M_PI / 2));
  // Frame 3 (the elbow) sits where the hand computation put it.
  EXPECT_LT((kin.FrameInWorld(q, 3).translation() - Eigen::Vector3d(0.045, 0, 0.55)).norm(),
            1e-15);
}

TEST(WamKinematics, MatchesAnIndependentDhProductOnRandomPostures) {
  const WamKinematics kin;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  for (int trial = 0; trial < 100; ++trial) {
    Vector7d q;
    for (int i = 0; i < 7; ++i) q[i] = u(rng);
    const Eigen::Isometry3d a = kin.Fk(q), b = IndependentFk(q);
    EXPECT_LT((a.matrix() - b.matrix()).norm(), 1e-14) << q.transpose();
  }
  EXPECT_LT((kin.Fk(StartPosture()).matrix() - IndependentFk(StartPosture()).matrix()).norm(),
            1e-14);
}

TEST(WamKinematics, BaseAndToolTransformsCompose) {
  WamGeometry g;
  g.X_WB.translation() = Eigen::Vector3d(0.1, -0.2, 0.3);
  g.X_WB.linear() = RotationFromRpy({0.1, -0.2, 0.7});
  g.X_FT.translation() = Eigen::Vector3d(0.0, 0.01, 0.05);
  g.X_FT.linear() = RotationFromRpy({0.0, 0.0, 0.3});
  const WamKinematics kin(g);
  const Vector7d q = StartPosture();
  const Eigen::Isometry3d expected = g.X_WB * IndependentFk(q) * g.X_FT;
  EXPECT_LT((kin.Fk(q).matrix() - expected.matrix()).norm(), 1e-14);
}

TEST(WamKinematics, JacobianMatchesFiniteDifferences) {
  WamGeometry g;
  g.X_WB.linear() = RotationFromRpy({0.0, 0.0, 0.4});
  g.X_FT.translation() = Eigen::Vector3d(0.02, 0.0, 0.1);  // a TCP off the flange axis
  const WamKinematics kin(g);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  const double h = 1e-6;
  for (int trial = 0; trial < 20; ++trial) {
    Vector7d q;
    for (int i = 0; i < 7; ++i) q[i] = u(rng);
    const Jacobian J = kin.GeometricJacobian(q);
    for (int i = 0; i < 7; ++i) {
      Vector7d qp = q, qm = q;
      qp[i] += h;
      qm[i] -= h;
      const Eigen::Isometry3d Xp = kin.Fk(qp), Xm = kin.Fk(qm);
      const Eigen::Vector3d v = (Xp.translation() - Xm.translation()) / (2 * h);
      const Eigen::Vector3d w = RotationError(Xp.linear(), Xm.linear()) / (2 * h);
      // Central differences: truncation O(h²) ≈ 1e-12, round-off ≈ 1e-16/h = 1e-10.
      EXPECT_LT((J.block<3, 1>(0, i) - v).norm(), 1e-8) << "joint " << i + 1;
      EXPECT_LT((J.block<3, 1>(3, i) - w).norm(), 1e-8) << "joint " << i + 1;
    }
  }
}

Vector7d RandomWithinLimits(const WamKinematics& kin, std::mt19937& rng, double margin) {
  const WamGeometry& g = kin.geometry();
  Vector7d q;
  for (int i = 0; i < 7; ++i) {
    std::uniform_real_distribution<double> u(g.lower_rad[i] + margin, g.upper_rad[i] - margin);
    q[i] = u(rng);
  }
  return q;
}

TEST(WamIk, RoundTripOnRandomPosesInsideTheLimits) {
  const WamKinematics kin;
  IkOptions o;
  o.position_tolerance_m = 1e-11;
  o.orientation_tolerance_rad = 1e-11;
  o.max_iterations = 300;
  std::mt19937 rng(2024);
  std::uniform_real_distribution<double> perturb(-0.3, 0.3);
  long iterations = 0;
  const int kTrials = 300;
  for (int trial = 0; trial < kTrials; ++trial) {
    const Vector7d q_true = RandomWithinLimits(kin, rng, 0.05);
    const Eigen::Isometry3d target = kin.Fk(q_true);
    Vector7d seed = q_true;
    for (int i = 0; i < 7; ++i) seed[i] += perturb(rng);
    const IkResult r = kin.Ik(target, seed, StartPosture(), o);
    ASSERT_TRUE(r.converged) << "trial " << trial << ": residual " << r.position_error_m
                             << " m, " << r.orientation_error_rad << " rad; q_true "
                             << q_true.transpose();
    const Eigen::Isometry3d X = kin.Fk(r.q);
    EXPECT_LT((X.translation() - target.translation()).norm(), 1e-9);
    EXPECT_LT(RotationError(target.linear(), X.linear()).norm(), 1e-9);
    EXPECT_TRUE(kin.WithinLimits(r.q)) << r.q.transpose();
    iterations += r.iterations;
  }
  RecordProperty("mean_iterations", std::to_string(static_cast<double>(iterations) / kTrials));
  std::printf("IK round trip: %d poses, mean %.2f iterations (seed +-0.3 rad)\n", kTrials,
              static_cast<double>(iterations) / kTrials);
}

TEST(WamIk, ResultsStayWithinTheLimitsEvenWhenTheTargetIsNotReachable) {
  const WamKinematics kin;
  IkOptions o;
  o.max_iterations = 60;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.2, 1.2);
  int unreachable = 0;
  for (int trial = 0; trial < 60; ++trial) {
    // Random targets, many out of reach (|p| up to 2 m) or needing joints past the limits.
    Eigen::Isometry3d target = Eigen::Isometry3d::Identity();
    target.translation() = Eigen::Vector3d(u(rng), u(rng), u(rng));
    target.linear() = RotationFromRpy({3 * u(rng), 3 * u(rng), 3 * u(rng)});
    const IkResult r = kin.Ik(target, StartPosture(), StartPosture(), o);
    EXPECT_TRUE(kin.WithinLimits(r.q)) << r.q.transpose();
    if (!r.converged) ++unreachable;
  }
  EXPECT_GT(unreachable, 0);  // the set does contain targets out of reach
}

TEST(WamIk, ATargetThatNeedsAJointAtItsLimitIsReachedWithThatJointClamped) {
  const WamKinematics kin;
  Vector7d q_true = StartPosture();
  q_true[3] = kin.geometry().upper_rad[3];  // the elbow at its upper stop (3.1 rad)
  const Eigen::Isometry3d target = kin.Fk(q_true);
  IkOptions o;
  o.max_iterations = 300;
  Vector7d seed = q_true;
  seed[3] -= 0.3;
  seed[1] += 0.2;
  const IkResult r = kin.Ik(target, seed, StartPosture(), o);
  EXPECT_TRUE(r.converged) << r.position_error_m << " m " << r.orientation_error_rad << " rad";
  EXPECT_TRUE(kin.WithinLimits(r.q));
}

TEST(WamIk, NullSpaceTermPullsTowardTheRestPosture) {
  const WamKinematics kin;
  const Vector7d rest = StartPosture();
  const Eigen::Isometry3d target = kin.Fk(rest);
  Vector7d seed = rest;
  seed[0] += 0.25;
  seed[2] -= 0.25;
  seed[4] += 0.2;
  IkOptions with, without;
  with.nullspace_gain = 0.3;
  without.nullspace_gain = 0.0;
  const IkResult a = kin.Ik(target, seed, rest, with);
  const IkResult b = kin.Ik(target, seed, rest, without);
  ASSERT_TRUE(a.converged);
  ASSERT_TRUE(b.converged);
  // Both reach the pose; the posture term leaves the arm nearer the rest posture.
  EXPECT_LT((a.q - rest).norm(), (b.q - rest).norm());
}

TEST(WamIk, IdenticalTargetNeedsNoIteration) {
  const WamKinematics kin;
  const IkResult r = kin.Ik(kin.Fk(StartPosture()), StartPosture(), StartPosture(), IkOptions());
  EXPECT_TRUE(r.converged);
  EXPECT_EQ(r.iterations, 0);
  EXPECT_EQ(r.q, StartPosture());
}

}  // namespace
}  // namespace clothmpc::wam
