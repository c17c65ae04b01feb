// effect/actuation_delay: exact whole-step shifts, interpolated fractions, the initial hold.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "clothmpc/common/error.h"
#include "clothmpc/effects/effect_test_harness.h"
#include "clothmpc/testing/thrown.h"

namespace clothmpc::effects::testing {
namespace {

constexpr int kRows = 3, kCols = 3;
constexpr double kTs = 0.02;

// A command that moves every step (not linear in time, so interpolation errors would show).
clothmpc_grasp Command(int k) {
  const double t = k * kTs;
  return Grasp({-0.15 + 0.1 * std::sin(3 * t), 0.01 * k, 0.3 * t * t},
               {0.15 + 0.05 * t, std::cos(t), -0.2 * t});
}

// Runs `steps` steps at Ts, times accumulated as the host's wrapper does (t += dt).
std::vector<clothmpc_grasp> Steps(loader::EffectComponent& e, int steps) {
  const Eigen::VectorXd x0 = Flat(kRows, kCols, 0.3, 0.3);
  e.Reset(View(x0, kRows, kCols));
  std::vector<clothmpc_grasp> out;
  double t = 0;
  for (int k = 1; k <= steps; ++k) {
    t += kTs;
    out.push_back(e.TransformGrasp(Command(k), t));
  }
  return out;
}

clothmpc_grasp InitialCorners() {
  const Eigen::VectorXd x0 = Flat(kRows, kCols, 0.3, 0.3);
  const int n = kRows * kCols;
  return Grasp(mesh::NodePosition(x0, n, n - kCols), mesh::NodePosition(x0, n, n - 1));
}

void ExpectSame(const clothmpc_grasp& a, const clothmpc_grasp& b, const std::string& what) {
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(a.left_W[i], b.left_W[i]) << what;
    EXPECT_EQ(a.right_W[i], b.right_W[i]) << what;
  }
}

TEST(ActuationDelay, ZeroDelayIsTheIdentity) {
  auto e = MakeEffect(CLOTHMPC_EFFECT_PLUGIN, nlohmann::json::object(), kRows, kCols);
  EXPECT_EQ(e->info().hooks, CLOTHMPC_EFFECT_GRASP);
  const auto out = Steps(*e, 50);
  for (int k = 1; k <= 50; ++k) ExpectSame(out[k - 1], Command(k), "step " + std::to_string(k));
}

TEST(ActuationDelay, WholeStepsShiftTheCommandExactly) {
  for (int steps : {1, 3, 7}) {
    auto e = MakeEffect(CLOTHMPC_EFFECT_PLUGIN, {{"delay_s", steps * kTs}}, kRows, kCols);
    const auto out = Steps(*e, 60);
    for (int k = 1; k <= 60; ++k) {
      ExpectSame(out[k - 1], k > steps ? Command(k - steps) : InitialCorners(),
                 std::to_string(steps) + " steps, step " + std::to_string(k));
    }
  }
}

TEST(ActuationDelay, FractionalDelayInterpolatesTheCommandHistory) {
  // d = 2.25 Ts: u(t_k - d) = 0.75 u_{k-2} + 0.25 u_{k-3} (linear in time between samples).
  auto e = MakeEffect(CLOTHMPC_EFFECT_PLUGIN, {{"delay_s", 2.25 * kTs}}, kRows, kCols);
  const auto out = Steps(*e, 40);
  for (int k = 4; k <= 40; ++k) {
    const clothmpc_grasp a = Command(k - 2), b = Command(k - 3);
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(out[k - 1].left_W[i], 0.75 * a.left_W[i] + 0.25 * b.left_W[i], 1e-12);
      EXPECT_NEAR(out[k - 1].right_W[i], 0.75 * a.right_W[i] + 0.25 * b.right_W[i], 1e-12);
    }
  }
  // Between t = 0 and the first command: the initial corners and command 1 interpolated.
  const clothmpc_grasp c0 = InitialCorners(), c1 = Command(1);
  const auto early = Steps(*e, 3);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(early[1].left_W[i], c0.left_W[i]);  // t = 2 Ts < d
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(early[2].left_W[i], 0.75 * c1.left_W[i] + 0.25 * c0.left_W[i], 1e-12);
  }
}

TEST(ActuationDelay, ResetStartsOverIdentically) {
  auto e = MakeEffect(CLOTHMPC_EFFECT_PLUGIN, {{"delay_s", 0.033}}, kRows, kCols);
  const auto first = Steps(*e, 30), second = Steps(*e, 30);
  for (size_t k = 0; k < first.size(); ++k) ExpectSame(first[k], second[k], "after reset");
}

TEST(ActuationDelay, RefusesADelayLongerThanItsHistory) {
  EXPECT_THAT(::clothmpc::testing::ThrownMessage<InputError>(
                  [] { MakeEffect(CLOTHMPC_EFFECT_PLUGIN, {{"delay_s", 2.0}}, kRows, kCols); }),
              ::testing::HasSubstr("effect/actuation_delay: delay_s = 2; expected a "
                                   "number in [0, max_delay_s = 1] [s]"));
  auto e = MakeEffect(CLOTHMPC_EFFECT_PLUGIN, {{"max_delay_s", 0.1}}, kRows, kCols);
  EXPECT_THROW(e->SetParams(Eigen::VectorXd::Constant(1, 0.2)), RuntimeError);
  EXPECT_THROW(e->SetParams(Eigen::VectorXd::Constant(1, -0.01)), RuntimeError);
  e->SetParams(Eigen::VectorXd::Constant(1, 0.1));
  EXPECT_EQ(e->Params()[0], 0.1);
}

}  // namespace
}  // namespace clothmpc::effects::testing
