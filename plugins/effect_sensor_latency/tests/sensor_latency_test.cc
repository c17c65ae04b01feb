// effect/sensor_latency: the reported state is the true one latency_s ago.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "clothmpc/common/error.h"
#include "clothmpc/effects/effect_test_harness.h"

namespace clothmpc::effects::testing {
namespace {

constexpr int kRows = 3, kCols = 4;
constexpr double kTs = 0.015;

// A true state that changes every step, nonlinearly in time.
Eigen::VectorXd TrueState(int k) {
  Eigen::VectorXd x = Flat(kRows, kCols, 0.3, 0.2);
  for (Eigen::Index i = 0; i < x.size(); ++i) x[i] += std::sin(0.1 * k + 0.01 * i) * (k > 0);
  return x;
}

std::vector<Eigen::VectorXd> Steps(loader::EffectComponent& e, int steps) {
  const Eigen::VectorXd x0 = TrueState(0);
  std::vector<Eigen::VectorXd> out(1);
  e.Reset(View(x0, kRows, kCols));
  e.TransformOutput(View(x0, kRows, kCols, 0.0), out[0]);
  double t = 0;
  for (int k = 1; k <= steps; ++k) {
    t += kTs;
    const Eigen::VectorXd x = TrueState(k);
    out.emplace_back();
    e.TransformOutput(View(x, kRows, kCols, t), out.back());
  }
  return out;
}

TEST(SensorLatency, ZeroLatencyReportsTheTrueState) {
  auto e = MakeEffect(CLOTHMPC_EFFECT_PLUGIN, nlohmann::json::object(), kRows, kCols, kTs);
  EXPECT_EQ(e->info().hooks, CLOTHMPC_EFFECT_OUTPUT);
  const auto out = Steps(*e, 40);
  for (int k = 0; k <= 40; ++k) EXPECT_EQ(out[k], TrueState(k)) << k;
}

TEST(SensorLatency, WholeStepsReportTheStateKStepsAgoExactly) {
  auto e = MakeEffect(CLOTHMPC_EFFECT_PLUGIN, {{"latency_s", 4 * kTs}}, kRows, kCols, kTs);
  const auto out = Steps(*e, 40);
  for (int k = 0; k <= 40; ++k) EXPECT_EQ(out[k], TrueState(std::max(0, k - 4))) << k;
}

TEST(SensorLatency, FractionsInterpolateAndTheStartHoldsTheInitialState) {
  auto e = MakeEffect(CLOTHMPC_EFFECT_PLUGIN, {{"latency_s", 1.5 * kTs}}, kRows, kCols, kTs);
  const auto out = Steps(*e, 20);
  EXPECT_EQ(out[1], TrueState(0));  // t - L < 0
  for (int k = 2; k <= 20; ++k) {
    const Eigen::VectorXd expected = 0.5 * TrueState(k - 1) + 0.5 * TrueState(k - 2);
    EXPECT_LT((out[k] - expected).cwiseAbs().maxCoeff(), 1e-14) << k;
  }
}

TEST(SensorLatency, ResetStartsOverIdentically) {
  auto e = MakeEffect(CLOTHMPC_EFFECT_PLUGIN, {{"latency_s", 0.1}}, kRows, kCols, kTs);
  const auto a = Steps(*e, 25), b = Steps(*e, 25);
  for (size_t k = 0; k < a.size(); ++k) EXPECT_EQ(a[k], b[k]);
}

TEST(SensorLatency, RefusesBadLatencies) {
  EXPECT_THROW(MakeEffect(CLOTHMPC_EFFECT_PLUGIN, {{"latency_s", -0.1}}, kRows, kCols), InputError);
  EXPECT_THROW(MakeEffect(CLOTHMPC_EFFECT_PLUGIN, {{"latency_s", 0.5}, {"max_latency_s", 0.2}},
                          kRows, kCols),
               InputError);
  auto e = MakeEffect(CLOTHMPC_EFFECT_PLUGIN, nlohmann::json::object(), kRows, kCols);
  EXPECT_THROW(e->SetParams(Eigen::VectorXd::Constant(1, 1.5)), RuntimeError);
}

}  // namespace
}  // namespace clothmpc::effects::testing
