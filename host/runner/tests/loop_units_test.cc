// The closed loop's units, without a run: the command guard, the sequence player (hold and
// time alignment) and the KPI counters.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "clothmpc/common/error.h"
#include "clothmpc/runner/command_guard.h"
#include "clothmpc/runner/host_step.h"
#include "clothmpc/runner/kpi_accumulator.h"
#include "clothmpc/runner/modelled_optimiser.h"
#include "clothmpc/runner/sequence_player.h"
#include "../src/scheduler.h"

namespace clothmpc::runner {
namespace {

using ::testing::HasSubstr;
using Eigen::Vector3d;

// A level rigid piece along world x: the local frame is the world frame up to the sign of y, z.
mesh::CornerPair Level() { return {Vector3d(-0.15, -0.4, 0.0), Vector3d(0.15, -0.4, 0.0)}; }

mesh::CornerPair Moved(const mesh::CornerPair& c, const Vector3d& d) { return {c.left_W + d, c.right_W + d}; }

// Exact arithmetic is not promised: the local rotation and back cost a few ulp.
constexpr double kTol = 1e-15;

TEST(CommandGuard, LeavesAStepWithinTheBoundsAlone) {
  const mesh::CornerPair from = Level();
  const GuardedCommand g = GuardCommand(from, Moved(from, Vector3d(0.001, -0.002, 0.003)), 0.005, Workspace{});
  EXPECT_FALSE(g.workspace_clamped);
  EXPECT_LT((g.corners.left_W - Moved(from, Vector3d(0.001, -0.002, 0.003)).left_W).norm(), kTol);
  EXPECT_LT((g.corners.right_W - Moved(from, Vector3d(0.001, -0.002, 0.003)).right_W).norm(), kTol);
}

TEST(CommandGuard, ClampsEachLocalAxisToTheStepBound) {
  const mesh::CornerPair from = Level();
  const GuardedCommand g = GuardCommand(from, Moved(from, Vector3d(0.02, 0.001, -0.5)), 0.005, Workspace{});
  const Eigen::Matrix3d R_WL = mesh::LocalFrame(from);
  for (const auto& [to, start] : {std::pair{g.corners.left_W, from.left_W}, std::pair{g.corners.right_W, from.right_W}}) {
    const Vector3d d = R_WL.transpose() * (to - start);
    EXPECT_NEAR(std::abs(d[0]), 0.005, kTol);  // 2 cm asked: the bound
    EXPECT_NEAR(std::abs(d[1]), 0.001, kTol);  // within the bound: kept
    EXPECT_NEAR(std::abs(d[2]), 0.005, kTol);
  }
  EXPECT_FALSE(g.workspace_clamped);
}

TEST(CommandGuard, ANonFiniteCornerHoldsTheLastCommand) {
  const mesh::CornerPair from = Level();
  mesh::CornerPair broken = Moved(from, Vector3d(0.001, 0, 0));
  broken.right_W[2] = std::numeric_limits<double>::quiet_NaN();
  const GuardedCommand g = GuardCommand(from, broken, 0.005, Workspace{});
  EXPECT_EQ(g.corners.left_W, from.left_W);
  EXPECT_EQ(g.corners.right_W, from.right_W);
}

TEST(CommandGuard, ShortensAStepOutOfTheBoxAlongItsDirection) {
  const mesh::CornerPair from = Level();
  Workspace box;
  box.max_m = Vector3d(1, 1, 0.002);  // 2 mm above the corners
  const GuardedCommand g = GuardCommand(from, Moved(from, Vector3d(0.004, 0, 0.004)), 0.005, box);
  EXPECT_TRUE(g.workspace_clamped);
  // On the box's face, on the line of the step: half of it.
  EXPECT_NEAR(g.corners.left_W[2], 0.002, kTol);
  EXPECT_NEAR(g.corners.left_W[0] - from.left_W[0], 0.002, kTol);
  EXPECT_NEAR(g.corners.right_W[0] - from.right_W[0], 0.002, kTol);
}

TEST(CommandGuard, ThePlannedUpperCornersAreTheCommandUnlessABSomHoldsThemThereToRounding) {
  const mesh::Grid g{4, 4};
  const int n = g.num_nodes();
  const mesh::CornerPair cmd = Level();
  auto state = [&](const Vector3d& off_left) {
    Eigen::VectorXd x = Eigen::VectorXd::Zero(6 * n);
    for (int a = 0; a < 3; ++a) {
      x[a * n + g.upper_left()] = cmd.left_W[a] + off_left[a];
      x[a * n + g.upper_right()] = cmd.right_W[a];
    }
    return x;
  };
  // A B-SOM's corner off by rounding is left bit for bit; off by a blended millimetre, set.
  Eigen::VectorXd rounding = state(Vector3d(1e-12, 0, 0));
  SetUpperCornersToCommand(rounding, g, cmd, /*estimator=*/true);
  EXPECT_EQ(rounding[g.upper_left()], cmd.left_W[0] + 1e-12);
  Eigen::VectorXd blended = state(Vector3d(0.001, -0.002, 0.0005));
  SetUpperCornersToCommand(blended, g, cmd, true);
  for (int a = 0; a < 3; ++a) EXPECT_EQ(blended[a * n + g.upper_left()], cmd.left_W[a]) << a;
  // A filter's (or no observer's) corners are always the command; other nodes are untouched.
  Eigen::VectorXd filtered = state(Vector3d(1e-12, 0, 0));
  filtered[0] = 0.123;
  SetUpperCornersToCommand(filtered, g, cmd, false);
  EXPECT_EQ(filtered[g.upper_left()], cmd.left_W[0]);
  EXPECT_EQ(filtered[0], 0.123);
}

TEST(SequencePlayer, ProposesTheLastCommandUntilTheFirstSequenceAndCountsThatAsHeldOnlyAfterASolve) {
  SequencePlayer p(3);
  const PlayedStep before = p.Next(Level(), false);  // the wall clock's start: no solve finished yet
  EXPECT_FALSE(before.held);
  EXPECT_EQ(before.sequence_id, -1);
  EXPECT_EQ(before.corners.left_W, Level().left_W);
  EXPECT_TRUE(p.Next(Level(), true).held);  // every solve so far failed
}

mpc::Sequence Seq(int hp, int id, int made_at_step) {
  mpc::Sequence s;
  for (int i = 0; i < hp; ++i) {
    s.absolute_W.push_back(Moved(Level(), Vector3d(0.001 * (i + 1), 0, 0)));
    Eigen::Matrix<double, 6, 1> u = Eigen::Matrix<double, 6, 1>::Constant(0.001);
    s.inputs_local.push_back(u * (i + 1));
  }
  s.id = id;
  s.made_at_step = made_at_step;
  return s;
}

TEST(SequencePlayer, PlaysEveryElementThenHoldsTheLast) {
  SequencePlayer p(3);
  p.Adopt(Seq(3, 7, 0), 0, false);
  for (int i = 0; i < 3; ++i) {
    const PlayedStep s = p.Next(Level(), true);
    EXPECT_FALSE(s.held) << i;
    EXPECT_EQ(s.sequence_id, 7);
    EXPECT_EQ(s.index, i);
    EXPECT_DOUBLE_EQ(s.input_local[0], 0.001 * (i + 1));
    EXPECT_DOUBLE_EQ(s.corners.left_W[0], Level().left_W[0] + 0.001 * (i + 1));
  }
  for (int i = 3; i < 5; ++i) {
    const PlayedStep s = p.Next(Level(), true);
    EXPECT_TRUE(s.held) << i;
    EXPECT_EQ(s.index, i);
    EXPECT_TRUE(s.input_local.isZero());  // holding: no displacement
    EXPECT_DOUBLE_EQ(s.corners.left_W[0], Level().left_W[0] + 0.003);  // the last element
  }
}

TEST(SequencePlayer, TimeAlignmentStartsALateSequenceAtTheCurrentStep) {
  EXPECT_EQ(SequencePlayer::StartIndex(5, 3, true), 2);
  EXPECT_EQ(SequencePlayer::StartIndex(5, 3, false), 0);
  EXPECT_EQ(SequencePlayer::StartIndex(3, 5, true), 0);  // never before the first element
  SequencePlayer p(4);
  p.Adopt(Seq(4, 1, 3), 5, true);
  EXPECT_EQ(p.Next(Level(), true).index, 2);
  p.Adopt(Seq(4, 2, 3), 9, true);  // planned 6 steps ago: used up, held at once
  const PlayedStep late = p.Next(Level(), true);
  EXPECT_TRUE(late.held);
  EXPECT_EQ(late.sequence_id, 2);
}

// The step at which what `o` holds arrives (-1: not within 20 steps of `from`).
int ArrivalStep(ModelledOptimiser<int>& o, int from) {
  for (int k = from; k < from + 20; ++k) {
    if (o.Arrived(k)) return k;
  }
  return -1;
}

TEST(ModelledOptimiser, ASolveArrivesAtTheFirstStepAfterItsTimeAndKeepsTheOptimiserBusyTillThen) {
  ModelledOptimiser<int> waited(0.0, 0.02, 0.125);
  EXPECT_TRUE(waited.Free(0));
  ASSERT_TRUE(waited.Take(0));
  waited.Hold(7);
  EXPECT_EQ(waited.Arrived(0), std::optional<int>(7));  // no modelled time: played at its own step
  EXPECT_FALSE(waited.Arrived(1));                      // once
  EXPECT_TRUE(waited.Free(1));
  ModelledOptimiser<int> short_solve(0.005, 0.02, 0.125);
  ASSERT_TRUE(short_solve.Take(3));
  short_solve.Hold(1);
  EXPECT_FALSE(short_solve.Free(3));
  EXPECT_EQ(ArrivalStep(short_solve, 3), 4);  // shorter than a step: read at the next one
  EXPECT_TRUE(short_solve.Free(4));
  ModelledOptimiser<int> slow(0.1, 0.02, 0.125);
  ASSERT_TRUE(slow.Take(0));
  slow.Hold(1);
  EXPECT_FALSE(slow.Free(4));
  EXPECT_EQ(ArrivalStep(slow, 0), 5);  // exactly 5 steps
  EXPECT_TRUE(slow.Free(5));
  ASSERT_TRUE(slow.Take(5));
  slow.Hold(2);
  EXPECT_EQ(ArrivalStep(slow, 5), 10);
  ModelledOptimiser<int> between(0.03, 0.02, 0.125);
  ASSERT_TRUE(between.Take(0));
  between.Hold(1);
  EXPECT_EQ(ArrivalStep(between, 0), 2);
}

TEST(ModelledOptimiser, ASolveAtOrPastTheHardLimitIsDroppedAndTheNextIsTakenAtTheLimit) {
  ModelledOptimiser<int> o(0.125, 0.02, 0.125);
  EXPECT_FALSE(o.Take(0));
  EXPECT_EQ(ArrivalStep(o, 0), -1);
  EXPECT_FALSE(o.Free(6));
  EXPECT_TRUE(o.Free(7));  // 0.125 s = 6.25 steps: the first step after it
}

// A loop that records when each request is made and which sequence each step plays.
class FakeSteps final : public ControlSteps {
 public:
  bool Interrupted(int) override { return false; }
  mpc::PlanRequest Request(int k) override {
    requested.push_back(k);
    mpc::PlanRequest r;
    r.step = k;
    return r;
  }
  SolveOutcome Solve(const mpc::PlanRequest& request, double, StopContext*) override {
    SolveOutcome s;
    s.usable = true;
    s.sequence.id = request.step;
    s.sequence.made_at_step = request.step;
    return s;
  }
  void Finished(const SolveOutcome& s) override { finished.push_back(s.timed_out ? -1 - s.sequence.id : s.sequence.id); }
  void Step(int k, mpc::Sequence* fresh, bool, const SolveOutcome*) override {
    adopted.push_back(fresh != nullptr ? fresh->made_at_step : -1);
    (void)k;
  }
  std::vector<int> requested, finished, adopted;
};

TEST(Scheduler, WithAModelledSolveTimeEachSequenceArrivesLateAndTheOptimiserSkipsTheRequestsMeanwhile) {
  FakeSteps steps;
  Kpis kpis;
  Scheduler(8, 0.02, /*wall=*/false, /*time_align=*/false, /*hard_limit_s=*/0.125, /*solve_time_s=*/0.05).Run(steps, kpis);
  // 0.05 s = 2.5 steps: a solve taken at k arrives at k + 3, when the next request is taken.
  EXPECT_EQ(steps.requested, (std::vector<int>{0, 3, 6}));
  EXPECT_EQ(steps.adopted, (std::vector<int>{-1, -1, -1, 0, -1, -1, 3, -1}));
  EXPECT_EQ(steps.finished, (std::vector<int>{0, 3}));  // the solve of step 6 was still running

  FakeSteps waited;
  Scheduler(4, 0.02, false, false, 0.125, 0.0).Run(waited, kpis);
  EXPECT_EQ(waited.requested, (std::vector<int>{0, 1, 2, 3}));
  EXPECT_EQ(waited.adopted, (std::vector<int>{0, 1, 2, 3}));

  FakeSteps dropped;
  Scheduler(8, 0.02, false, false, 0.06, 0.08).Run(dropped, kpis);  // every solve past the limit
  EXPECT_EQ(dropped.requested, (std::vector<int>{0, 3, 6}));
  EXPECT_EQ(dropped.adopted, std::vector<int>(8, -1));
  EXPECT_EQ(dropped.finished, (std::vector<int>{-1, -4, -7}));
}

TEST(KpiAccumulator, CountsSolvesTimeoutsFailuresAndTheFirstError) {
  KpiAccumulator k;
  SolveRecord ok;
  ok.usable = true;
  ok.seconds = 0.002;
  SolveRecord late;
  late.timed_out = true;
  late.seconds = 0.010;
  SolveRecord failed;
  failed.error = "first";
  failed.seconds = 0.003;
  SolveRecord nan;
  nan.invalid_estimate = true;
  SolveRecord failed_again;
  failed_again.error = "second";
  for (const SolveRecord& s : {ok, late, failed, nan, failed_again}) k.AddSolve(s);
  const Kpis& r = k.kpis();
  EXPECT_EQ(r.solves, 5);
  EXPECT_EQ(r.timeouts, 1);
  EXPECT_EQ(r.solver_failures, 3);  // a timeout is not a failure; an invalid estimate is
  EXPECT_EQ(r.solver_errors, 2);
  EXPECT_EQ(r.first_solver_error, "first");
  EXPECT_EQ(r.invalid_estimates, 1);
  EXPECT_DOUBLE_EQ(r.kpi2_s, 0.015 / 5);  // eq. (KPI2): the mean over every solve
  EXPECT_DOUBLE_EQ(r.kpi2_max_s, 0.010);
}

TEST(KpiAccumulator, CountsHeldFallbackAndClampedStepsAndFeedback) {
  KpiAccumulator k;
  k.AddStep(false, false, false);
  k.AddStep(false, true, false);
  k.AddStep(true, true, true);
  for (int outcome : {CLOTHMPC_FEEDBACK_ACCEPTED, CLOTHMPC_FEEDBACK_ACCEPTED, CLOTHMPC_FEEDBACK_LATE,
                      CLOTHMPC_FEEDBACK_FAR, CLOTHMPC_FEEDBACK_PASSED, CLOTHMPC_FEEDBACK_INVALID}) {
    k.AddFeedback(outcome);
  }
  k.AddVisionUnusable();
  const Kpis& r = k.kpis();
  EXPECT_EQ(r.held_steps, 1);
  EXPECT_EQ(r.fallback_steps, 2);
  EXPECT_EQ(r.workspace_clamped_steps, 1);
  EXPECT_EQ(r.feedback_accepted, 2);
  EXPECT_EQ(r.feedback_late, 1);
  EXPECT_EQ(r.feedback_far, 1);
  EXPECT_EQ(r.feedback_passed, 1);
  EXPECT_EQ(r.feedback_invalid, 1);
  EXPECT_EQ(r.vision_unusable, 1);
}

TEST(KpiAccumulator, MotionGivesTheLargestLocalStepAndTheLinkError) {
  KpiAccumulator k;
  const mesh::CornerPair from = Level();
  mesh::CornerPair to = Moved(from, Vector3d(0, 0, 0.003));
  to.right_W[0] += 0.001;  // the link 1 mm longer
  EXPECT_NEAR(k.AddMotion(from, to, 0.30), 0.001, 1e-12);
  EXPECT_NEAR(k.kpis().max_step_m, 0.003, 1e-12);
  EXPECT_NEAR(k.kpis().max_link_error_m, 0.001, 1e-12);
}

}  // namespace
// The host owns Ts: a plug-in that agrees (or reports none) gets the host's, another is refused.
TEST(HostStep, APluginThatDisagreesWithTheHostsTsIsAnError) {
  EXPECT_EQ(CheckedStep(0.02, 0.02, "/com: model/linear_com"), 0.02);
  EXPECT_EQ(CheckedStep(0.02, 0.0, "/com: model/linear_com"), 0.02);
  try {
    CheckedStep(0.02, 0.015, "/com: model/linear_com");
    FAIL() << "a Ts of 15 ms under a host at 20 ms was accepted";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("/com: model/linear_com steps at Ts = 0.015 s, the "
                                               "experiment's /controller/ts_s is 0.02 s"));
  }
}

}  // namespace clothmpc::runner
