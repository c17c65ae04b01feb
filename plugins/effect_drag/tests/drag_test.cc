// effect/drag against the closed form of a plate's normal drag, through its C vtable.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "clothmpc/common/error.h"
#include "clothmpc/effects/effect_test_harness.h"
#include "clothmpc/testing/thrown.h"

namespace clothmpc::effects::testing {
namespace {

using ::testing::HasSubstr;
using ::clothmpc::testing::ThrownMessage;

constexpr int kRows = 5, kCols = 4;
constexpr double kW = 0.3, kH = 0.2;  // area 0.06 m²

std::unique_ptr<loader::EffectComponent> Drag(double c1, double c2) {
  auto e = MakeEffect(CLOTHMPC_EFFECT_PLUGIN,
                      {{"linear_n_s_per_m3", c1}, {"quadratic_n_s2_per_m4", c2}}, kRows, kCols);
  e->Reset(View(Flat(kRows, kCols, kW, kH), kRows, kCols));
  return e;
}

// The flat cloth moving rigidly with velocity v.
Eigen::VectorXd Moving(const Eigen::Vector3d& v) {
  Eigen::VectorXd x = Flat(kRows, kCols, kW, kH);
  const int n = kRows * kCols;
  for (int a = 0; a < 3; ++a) x.segment((3 + a) * n, n).setConstant(v[a]);
  return x;
}

TEST(Drag, DefaultIsNoEffect) {
  auto e = MakeEffect(CLOTHMPC_EFFECT_PLUGIN, nlohmann::json::object(), kRows, kCols);
  e->Reset(View(Flat(kRows, kCols, kW, kH), kRows, kCols));
  EXPECT_EQ(e->info().hooks, CLOTHMPC_EFFECT_FORCE);
  EXPECT_THAT(e->ParamNames(), ::testing::ElementsAre("linear_n_s_per_m3", "quadratic_n_s2_per_m4"));
  EXPECT_TRUE((Force(*e, Moving({0.3, -2, 1}), kRows, kCols).array() == 0).all());
}

TEST(Drag, TotalForceOnAPlateMovingAlongItsNormalIsTheClosedForm) {
  // F = -A (c1 v + c2 |v| v) along the motion, whichever way the normal points.
  const double c1 = 0.8, c2 = 0.72;
  for (double v : {0.5, -1.5}) {
    auto e = Drag(c1, c2);
    const Eigen::Vector3d F = Total(Force(*e, Moving({0, v, 0}), kRows, kCols));
    const double expected = -kW * kH * (c1 * v + c2 * std::abs(v) * v);
    EXPECT_NEAR(F.y(), expected, 1e-14) << "v = " << v;
    EXPECT_NEAR(F.x(), 0, 1e-15);
    EXPECT_NEAR(F.z(), 0, 1e-15);
  }
}

TEST(Drag, OnlyTheNormalVelocityCounts) {
  auto e = Drag(1.0, 2.0);
  // In the plane (x, z): nothing.
  EXPECT_LT(Force(*e, Moving({1.0, 0, -0.5}), kRows, kCols).cwiseAbs().maxCoeff(), 1e-15);
  // 60° off the normal: v_n = v cos 60°, the force still along the normal.
  const double v = 2.0, vn = v * std::cos(M_PI / 3);
  const Eigen::Vector3d F =
      Total(Force(*e, Moving({v * std::sin(M_PI / 3), vn, 0}), kRows, kCols));
  EXPECT_NEAR(F.y(), -kW * kH * (vn + 2.0 * vn * vn), 1e-13);
  EXPECT_NEAR(F.x(), 0, 1e-14);
}

TEST(Drag, EachNodeCarriesItsShareOfTheArea) {
  // A quad's area is split between its 4 nodes: corner 1/4, edge 1/2, interior 1 cell.
  auto e = Drag(1.0, 0.0);
  const Eigen::VectorXd f = Force(*e, Moving({0, 1, 0}), kRows, kCols);
  const int n = kRows * kCols;
  const double cell = (kW / (kCols - 1)) * (kH / (kRows - 1));
  EXPECT_NEAR(f[n + 0], -0.25 * cell, 1e-15);            // lower-left corner
  EXPECT_NEAR(f[n + 1], -0.5 * cell, 1e-15);             // bottom edge
  EXPECT_NEAR(f[n + kCols + 1], -1.0 * cell, 1e-15);     // interior
}

TEST(Drag, FollowsTheTurnedCloth) {
  // The same cloth turned 30° about z, moving along its turned normal: the same magnitude.
  auto e = MakeEffect(CLOTHMPC_EFFECT_PLUGIN, {{"quadratic_n_s2_per_m4", 0.72}}, kRows, kCols);
  const double yaw = M_PI / 6;
  Eigen::VectorXd x = mesh::FlatMesh({kRows, kCols}, kW, kH, Eigen::Vector3d(0.1, 0.2, 0.3), yaw);
  e->Reset(View(x, kRows, kCols));
  const Eigen::Vector3d normal(-std::sin(yaw), std::cos(yaw), 0);
  const int n = kRows * kCols;
  for (int a = 0; a < 3; ++a) x.segment((3 + a) * n, n).setConstant(1.0 * normal[a]);
  const Eigen::Vector3d F = Total(Force(*e, x, kRows, kCols));
  EXPECT_NEAR((F + kW * kH * 0.72 * normal).norm(), 0, 1e-14);
}

TEST(Drag, RefusesBadParameters) {
  const auto create = [](const nlohmann::json& entry) {
    return [entry] { MakeEffect(CLOTHMPC_EFFECT_PLUGIN, entry, kRows, kCols); };
  };
  EXPECT_EQ(ThrownMessage<InputError>(create({{"linear_n_s_per_m3", -1}})),
            "effect/drag failed to create: effect/drag: /linear_n_s_per_m3 = -1; "
            "expected a number in [0, 1000000] [N s/m^3]");
  EXPECT_THAT(ThrownMessage<InputError>(create({{"linear", 1}})),
              HasSubstr("/linear is not a known key (did you mean \"linear_n_s_per_m3\"?); known: "
                        "linear_n_s_per_m3, quadratic_n_s2_per_m4"));
  auto e = Drag(1, 1);
  EXPECT_THAT(ThrownMessage<RuntimeError>([&] { e->SetParams(Eigen::Vector2d(0.5, -0.1)); }),
              HasSubstr("set_params: quadratic_n_s2_per_m4 = -0.1; expected a "
                        "number in [0, 1000000] [N s^2/m^4]"));
  EXPECT_EQ(e->Params(), Eigen::Vector2d(1, 1));  // unchanged
  EXPECT_THROW(e->SetParams(Eigen::Vector3d(1, 1, 1)), RuntimeError);  // wrong length
  e->SetParams(Eigen::Vector2d(0.25, 0.5));
  EXPECT_EQ(e->Params(), Eigen::Vector2d(0.25, 0.5));
}

TEST(Drag, ForceBeforeResetIsAnError) {
  auto e = MakeEffect(CLOTHMPC_EFFECT_PLUGIN, {{"linear_n_s_per_m3", 1}}, kRows, kCols);
  EXPECT_THROW(Force(*e, Moving({0, 1, 0}), kRows, kCols), RuntimeError);
}

}  // namespace
}  // namespace clothmpc::effects::testing
