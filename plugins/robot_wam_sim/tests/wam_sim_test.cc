// The simulated WAM (wam_sim.h): defaults against the project's trajectories, tracking lag,
// step response, clipping, unreachable poses and pushes.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "wam_sim.h"
#include "wam_sim_config.h"
#include "wam_test_util.h"

namespace clothmpc::wam {
namespace {

using ::testing::HasSubstr;
using testing::kTs;

WamSimOptions Defaults() {
  WamSimOptions o = ReadEntry(nlohmann::json::object()).sim;
  o.nominal_period_s = kTs;
  return o;
}

// The TCP at which the project's trajectories start (lower corners (∓0.15, −0.4, −0.05),
// square cloth 0.3 m, rigid piece 0.09 m): (0, −0.4, 0.34), pointing down.
Eigen::Isometry3d TrajectoryStartTcp() {
  return mesh::TcpFromCorners(testing::InitialUpperCorners(testing::Numbered(10).rows[0]),
                              testing::kTcpOffset);
}

TEST(WamSimDefaults, StartPostureFollowsTheTcpConventionNearTheCloth) {
  const WamSim sim(Defaults());
  const Eigen::Isometry3d X = sim.kinematics().Fk(StartPosture());
  // TcpFromCorners for a corner line along world +x: R_WT rows (0,1,0), (1,0,0), (0,0,-1).
  Eigen::Matrix3d R_conv;
  R_conv << 0, 1, 0, 1, 0, 0, 0, 0, -1;
  const double angle = RotationError(R_conv, X.linear()).norm();
  std::printf("FK(start posture): p = (%.4f, %.4f, %.4f) m, rotation %.4f rad from the "
              "convention\nR =\n",
              X.translation().x(), X.translation().y(), X.translation().z(), angle);
  for (int r = 0; r < 3; ++r) {
    std::printf("  %8.4f %8.4f %8.4f\n", X.linear()(r, 0), X.linear()(r, 1), X.linear()(r, 2));
  }
  EXPECT_LT(angle, 0.04);  // measured 0.029 rad
  // Measured p = (0.0008, -0.3885, 0.3497) m (python + this FK agree to 1e-4).
  EXPECT_LT((X.translation() - Eigen::Vector3d(0.0008, -0.3885, 0.3497)).norm(), 1e-4);
  // And 1.5 cm from where the trajectories put the TCP at t = 0.
  const Eigen::Isometry3d start = TrajectoryStartTcp();
  EXPECT_LT((start.translation() - Eigen::Vector3d(0, -0.4, 0.34)).norm(), 1e-12);
  EXPECT_LT((X.translation() - start.translation()).norm(), 0.02);
}

class WamSimTrajectory : public ::testing::TestWithParam<int> {};

TEST_P(WamSimTrajectory, StartsNearTheRestPostureAndTracksWithoutClipping) {
  const reference::Trajectory traj = testing::Numbered(GetParam());
  WamSim sim(Defaults());
  const Eigen::Isometry3d X0 =
      mesh::TcpFromCorners(testing::InitialUpperCorners(traj.rows[0]), testing::kTcpOffset);
  ASSERT_NO_THROW(sim.Reset(X0, 0.0));
  EXPECT_LT((sim.q() - StartPosture()).cwiseAbs().maxCoeff(), 0.1) << sim.q().transpose();
  double worst = 0;
  for (int k = 0; k < traj.size(); ++k) {
    sim.Command(testing::RigidTcp(traj.rows[k]), k * kTs);
    sim.Advance(kTs);
    worst = std::max(worst, (sim.ActualTcp().translation() -
                             testing::RigidTcp(traj.rows[k]).translation()).norm());
  }
  EXPECT_EQ(sim.clipped_total(), 0);
  EXPECT_EQ(sim.ik_failures(), 0);
  std::printf("traj %d: %d rows, max |desired - actual TCP| %.2f cm, IK %.2f iterations mean, "
              "%d max\n",
              GetParam(), traj.size(), 100 * worst, sim.ik_stats().mean(),
              sim.ik_stats().iterations_max);
}

INSTANTIATE_TEST_SUITE_P(ProjectTrajectories, WamSimTrajectory,
                         ::testing::Values(6, 8, 10, 13, 14, 15));

TEST(WamSimTracking, ErrorAnalysisTrajectoryLagsAsThePaperReports) {
  // Paper Sec. V-F: desired vs actual TCP, RMSE 1.7 cm, max 2.6 cm. The trajectory is
  // reconstructed (configs/trajectories/error_analysis.json); the MPC output is taken as the reference
  // plus the fixed cloth offset, as the paper's comparison does.
  const reference::Trajectory traj = testing::ErrorAnalysis();
  WamSim sim(Defaults());
  sim.Reset(testing::RigidTcp(traj.rows[0]), 0.0);
  double sum2 = 0, worst = 0, worst_angle = 0;
  for (int k = 0; k < traj.size(); ++k) {
    const Eigen::Isometry3d desired = testing::RigidTcp(traj.rows[k]);
    sim.Command(desired, k * kTs);
    sim.Advance(kTs);
    // Row k of the log: the command of step k and the actual TCP at its end (t_{k+1}).
    const Eigen::Isometry3d actual = sim.ActualTcp();
    const double e = (actual.translation() - desired.translation()).norm();
    sum2 += e * e;
    worst = std::max(worst, e);
    worst_angle = std::max(worst_angle, RotationError(desired.linear(), actual.linear()).norm());
  }
  const double rmse = std::sqrt(sum2 / traj.size());
  std::printf("error analysis: TCP RMSE %.2f cm, max %.2f cm, max rotation error %.4f rad "
              "(paper: 1.7, 2.6 cm); IK %.2f iterations mean, %d max\n",
              100 * rmse, 100 * worst, worst_angle, sim.ik_stats().mean(),
              sim.ik_stats().iterations_max);
  RecordProperty("rmse_cm", std::to_string(100 * rmse));
  RecordProperty("max_cm", std::to_string(100 * worst));
  EXPECT_EQ(sim.clipped_total(), 0);
  EXPECT_GE(rmse, 0.010);
  EXPECT_LE(rmse, 0.025);
  EXPECT_LE(worst, 0.04);
}

// A simulator with the options `o`, reset at rest on the trajectory's start TCP at t = 0.
WamSim StartedOnTheTrajectory(const WamSimOptions& o) {
  WamSim sim(o);
  sim.Reset(TrajectoryStartTcp(), 0.0);
  return sim;
}

TEST(WamSimStep, SettlesOnTheTargetWithoutSteadyStateErrorOrOvershoot) {
  WamSimOptions o = Defaults();
  o.safety.max_speed_m_s = 100;  // let the 5 cm step through unclipped
  WamSim sim = StartedOnTheTrajectory(o);
  const Eigen::Isometry3d start = TrajectoryStartTcp();
  Eigen::Isometry3d target = start;
  const Eigen::Vector3d step(0.05, 0.0, 0.0);
  target.translation() += step;
  const CommandOutcome out = sim.Command(target, 0.0);
  ASSERT_FALSE(out.clipped());
  double overshoot = 0;
  for (int k = 0; k < 200; ++k) {  // 4 s
    sim.Advance(kTs);
    const Eigen::Vector3d p = sim.ActualTcp().translation();
    // Progress along the step beyond the target.
    overshoot = std::max(overshoot, (p - start.translation()).dot(step.normalized()) - step.norm());
  }
  const Eigen::Isometry3d X = sim.ActualTcp();
  std::printf("5 cm step: overshoot %.3f mm, final error %.2e m\n", 1e3 * overshoot,
              (X.translation() - target.translation()).norm());
  // Critically damped joints (ζ = 1) do not overshoot in joint space; the map to the TCP is
  // nonlinear, so allow 2 % of the step.
  EXPECT_LT(overshoot, 0.02 * step.norm());
  EXPECT_LT((X.translation() - target.translation()).norm(), 1e-6);
  EXPECT_LT(RotationError(target.linear(), X.linear()).norm(), 1e-6);
  EXPECT_LT(sim.qd().norm(), 1e-4);
}

TEST(WamSimClipping, ACommandOneMetreAwayIsScaledToTheSpeedLimitAndCounted) {
  const WamSimOptions o = Defaults();
  WamSim sim = StartedOnTheTrajectory(o);
  const Eigen::Isometry3d start = TrajectoryStartTcp();
  Eigen::Isometry3d far = start;
  far.translation() += Eigen::Vector3d(0.0, -1.0, 0.0);  // 1 m away, also outside the box
  Eigen::Vector3d previous = sim.ActualTcp().translation();
  double fastest = 0;
  for (int k = 0; k < 150; ++k) {
    const CommandOutcome out = sim.Command(far, k * kTs);
    EXPECT_TRUE(out.clipped()) << k;
    EXPECT_TRUE(sim.InWorkspace(out.sent.translation(), 1e-12)) << k;
    sim.Advance(kTs);
    const Eigen::Vector3d p = sim.ActualTcp().translation();
    fastest = std::max(fastest, (p - previous).norm() / kTs);
    // The actual TCP stays in the box (1 mm: the servo's curved joint-space path).
    EXPECT_TRUE(sim.InWorkspace(p, 1e-3)) << k << ": " << p.transpose();
    previous = p;
  }
  EXPECT_EQ(sim.clipped_total(), 150);
  EXPECT_GT(sim.speed_clips(), 0);
  EXPECT_GT(sim.workspace_clips(), 0);
  // The arm walks out at the speed limit until the IK can no longer reach the pose (the
  // pointing-down TCP puts the wrist 6 cm above it) and then holds the last reachable target.
  const Eigen::Vector3d end = sim.ActualTcp().translation();
  std::printf("1 m command: fastest actual TCP speed %.3f m/s (limit %.2f), end (%.3f, %.3f, "
              "%.3f), %d speed clips, %d workspace clips, %d IK failures\n",
              fastest, o.safety.max_speed_m_s, end.x(), end.y(), end.z(), sim.speed_clips(),
              sim.workspace_clips(), sim.ik_failures());
  EXPECT_LT(end.y(), start.translation().y() - 0.25);  // it did go most of the way
  EXPECT_LT((end - sim.kinematics().Fk(sim.q_target()).translation()).norm(), 1e-4);
  // Averaged over a control period the servo never outruns the commands (critically damped).
  EXPECT_LE(fastest, o.safety.max_speed_m_s * 1.02);
}

TEST(WamSimClipping, ACommandBelowTheBoxIsProjectedOntoItsFace) {
  WamSimOptions o = Defaults();
  o.safety.box_min_m.z() = 0.25;
  WamSim sim = StartedOnTheTrajectory(o);
  const Eigen::Isometry3d start = TrajectoryStartTcp();  // z = 0.34
  Eigen::Isometry3d X = start;
  int clipped = 0;
  for (int k = 0; k < 100; ++k) {
    // Walk down 5 mm per command (0.25 m/s: below the speed limit) to 8 mm under the box
    // floor (so that even the clipped commands stay within 2 cm of the last one sent).
    X.translation().z() = std::max(0.242, start.translation().z() - 0.005 * (k + 1));
    const CommandOutcome out = sim.Command(X, k * kTs);
    EXPECT_FALSE(out.speed_clipped);
    if (out.workspace_clipped) {
      ++clipped;
      EXPECT_NEAR(out.sent.translation().z(), 0.25, 1e-12);
    }
    sim.Advance(kTs);
    EXPECT_GE(sim.ActualTcp().translation().z(), 0.25 - 1e-3);
  }
  EXPECT_EQ(sim.clipped_total(), clipped);
  EXPECT_GT(clipped, 70);
  sim.Advance(2.0);  // settle on the last (projected) target
  EXPECT_NEAR(sim.ActualTcp().translation().z(), 0.25, 1e-6);
}

TEST(WamSimClipping, AFastTurnIsSlerpedToTheAngularLimit) {
  const WamSimOptions o = Defaults();
  WamSim sim = StartedOnTheTrajectory(o);
  const Eigen::Isometry3d start = TrajectoryStartTcp();
  Eigen::Isometry3d turned = start;
  turned.linear() = Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()) * start.linear();
  const CommandOutcome out = sim.Command(turned, 0.0);
  EXPECT_TRUE(out.speed_clipped);
  EXPECT_NEAR(RotationError(out.sent.linear(), start.linear()).norm(),
              o.safety.max_angular_speed_rad_s * kTs, 1e-9);
  EXPECT_EQ(sim.clipped_total(), 1);
}

TEST(WamSimClipping, AnUnreachablePoseKeepsTheLastTargetAndIsCounted) {
  WamSimOptions o = Defaults();
  // A narrow elbow: the joint cannot leave ±0.01 rad around the rest posture's elbow.
  WamSim probe(o);
  const Eigen::Isometry3d start = TrajectoryStartTcp();
  probe.Reset(start, 0.0);
  o.geometry.lower_rad[3] = probe.q()[3] - 0.01;
  o.geometry.upper_rad[3] = probe.q()[3] + 0.01;
  o.rest_rad[3] = probe.q()[3];
  WamSim sim(o);
  sim.Reset(start, 0.0);
  // Walk out 9 mm per command (within the speed limit) until the narrow elbow cannot follow.
  Eigen::Isometry3d X = start;
  CommandOutcome out;
  int k = 0;
  while (!out.ik_failed && k < 40) {
    X.translation().y() -= 0.009;
    out = sim.Command(X, k * kTs);
    ++k;
  }
  ASSERT_TRUE(out.ik_failed) << "the narrow elbow should make the pose unreachable";
  EXPECT_FALSE(out.speed_clipped);
  EXPECT_FALSE(out.workspace_clipped);
  const Vector7d kept = sim.q_target();
  EXPECT_EQ(sim.clipped_total(), 1);
  EXPECT_EQ(sim.ik_failures(), 1);
  // The failed command changed nothing: the joints keep the last reachable target, and the
  // next command is again judged against the last pose sent.
  X.translation().y() -= 0.009;
  const CommandOutcome again = sim.Command(X, k * kTs);
  EXPECT_TRUE(again.ik_failed);
  EXPECT_EQ(sim.q_target(), kept);
  EXPECT_TRUE(sim.kinematics().WithinLimits(kept));
  EXPECT_EQ(sim.clipped_total(), 2);
}

TEST(WamSimReset, AnUnreachablePoseThrowsOneLineWithThePoseAndTheResidual) {
  WamSimOptions o = Defaults();
  o.safety.box_min_m = Eigen::Vector3d::Constant(-3);
  o.safety.box_max_m = Eigen::Vector3d::Constant(3);
  o.safety.max_reach_m = 2.0;
  WamSim sim(o);
  Eigen::Isometry3d X = TrajectoryStartTcp();
  X.translation() = Eigen::Vector3d(0.0, -1.2, 0.3);  // 1.24 m from the shoulder: too far
  try {
    sim.Reset(X, 0.0);
    FAIL() << "no throw";
  } catch (const std::runtime_error& e) {
    const std::string m = e.what();
    EXPECT_THAT(m, HasSubstr("reset: the initial TCP pose p_W = (0.0000, -1.2000, 0.3000) m, "
                             "q_xyzw = ("));
    EXPECT_THAT(m, HasSubstr(" is unreachable: IK residual 0.3"));
    EXPECT_THAT(m, HasSubstr("iterations from the rest posture (tolerance 1e-09 m, 1e-09 rad)"));
    EXPECT_EQ(m.find('\n'), std::string::npos);
  }
}

TEST(WamSimReset, APoseOutsideTheWorkspaceThrowsNamingTheBox) {
  WamSim sim(Defaults());
  Eigen::Isometry3d X = TrajectoryStartTcp();
  X.translation().y() = 0.3;  // behind the robot
  try {
    sim.Reset(X, 0.0);
    FAIL() << "no throw";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("is outside the workspace (box [-0.6, 0.6] x [-0.85, -0.1] "
                                    "x [0, 0.8] m, reach 0.85 m from the shoulder"));
  }
}

TEST(WamSimReset, StartsAtRestExactlyOnThePose) {
  WamSim sim(Defaults());
  const Eigen::Isometry3d X = TrajectoryStartTcp();
  sim.Reset(X, 1.5);
  EXPECT_EQ(sim.t_s(), 1.5);
  EXPECT_EQ(sim.qd(), Vector7d::Zero());
  EXPECT_LT((sim.ActualTcp().translation() - X.translation()).norm(), 1e-9);
  sim.Advance(1.0);  // holding still: nothing moves
  EXPECT_LT((sim.ActualTcp().translation() - X.translation()).norm(), 1e-9);
  EXPECT_DOUBLE_EQ(sim.t_s(), 2.5);
}

// A push of `kind` from t_start_s for duration_s (its size still zero).
Push PushOf(Push::Kind kind, double t_start_s, double duration_s) {
  Push p;
  p.kind = kind;
  p.t_start_s = t_start_s;
  p.duration_s = duration_s;
  return p;
}

// The default options with the one push `p`.
WamSimOptions PushedBy(const Push& p) {
  WamSimOptions o = Defaults();
  o.pushes = {p};
  return o;
}

TEST(WamSimPush, AJointPushDisplacesTheTcpAndTheServoRecovers) {
  Push p = PushOf(Push::Kind::kJoint, 0.5, 1.0);
  p.joint_acceleration_rad_s2 << 0, 0, 0, 3.0, 0, 0, 0;  // the elbow
  WamSim sim = StartedOnTheTrajectory(PushedBy(p));
  const Eigen::Isometry3d X = TrajectoryStartTcp();
  double peak = 0;
  for (int k = 0; k < 250; ++k) {  // 5 s, holding the same command
    sim.Command(X, k * kTs);
    sim.Advance(kTs);
    peak = std::max(peak, (sim.ActualTcp().translation() - X.translation()).norm());
  }
  std::printf("joint push 3 rad/s^2 on J4 for 1 s: peak TCP displacement %.2f cm\n", 100 * peak);
  EXPECT_GT(peak, 0.005);  // a visible disturbance (measured ~2 cm)
  EXPECT_LT((sim.ActualTcp().translation() - X.translation()).norm(), 1e-5);
  EXPECT_EQ(sim.clipped_total(), 0);
}

TEST(WamSimPush, ATcpPushOffsetsTheActualTcpByItsDisplacementAtThePeak) {
  Push p = PushOf(Push::Kind::kTcp, 1.0, 0.4);
  p.displacement_m = Eigen::Vector3d(0.0, 0.0, -0.02);
  WamSim sim = StartedOnTheTrajectory(PushedBy(p));
  const Eigen::Vector3d p0 = sim.ActualTcp().translation();
  sim.Advance(1.1);  // a quarter of the pulse: (1 − cos(π/2))/2 = 0.5
  EXPECT_LT((sim.ActualTcp().translation() - p0 - 0.5 * p.displacement_m).norm(), 1e-12);
  sim.Advance(0.1);  // the peak
  EXPECT_LT((sim.ActualTcp().translation() - p0 - p.displacement_m).norm(), 1e-12);
  sim.Advance(0.3);  // over
  EXPECT_LT((sim.ActualTcp().translation() - p0).norm(), 1e-12);
  EXPECT_EQ(sim.q(), sim.q_target());  // the joints never moved
}

TEST(WamSimPush, RaisedCosineProfile) {
  const Push p = PushOf(Push::Kind::kJoint, 2.0, 1.0);
  EXPECT_EQ(p.Profile(1.9), 0.0);
  EXPECT_EQ(p.Profile(2.0), 0.0);
  EXPECT_NEAR(p.Profile(2.5), 1.0, 1e-15);
  EXPECT_NEAR(p.Profile(2.25), 0.5, 1e-15);
  EXPECT_EQ(p.Profile(3.1), 0.0);
}

}  // namespace
}  // namespace clothmpc::wam
