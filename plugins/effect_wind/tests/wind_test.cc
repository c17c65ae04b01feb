// effect/wind against the closed form of the pressure of a steady wind on a plate.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "clothmpc/common/error.h"
#include "clothmpc/effects/effect_test_harness.h"
#include "clothmpc/testing/thrown.h"

namespace clothmpc::effects::testing {
namespace {

constexpr int kRows = 4, kCols = 6;
constexpr double kW = 0.5, kH = 0.3;  // area 0.15 m²

std::unique_ptr<loader::EffectComponent> Wind(const Eigen::Vector3d& w, double cd) {
  auto e = MakeEffect(CLOTHMPC_EFFECT_PLUGIN,
                      {{"velocity_x_m_per_s", w.x()}, {"velocity_y_m_per_s", w.y()},
                       {"velocity_z_m_per_s", w.z()}, {"drag_coefficient", cd}},
                      kRows, kCols);
  e->Reset(View(Flat(kRows, kCols, kW, kH), kRows, kCols));
  return e;
}

TEST(Wind, StillClothIsPushedAlongItsNormalWithTheDynamicPressure) {
  // F = ½ ρ C_d A (w·n)|w·n| n: here n = ±y, w·n = ±3 m/s -> 0.5 1.2 1.2 0.15 9 = 0.972 N.
  auto e = Wind({0.0, 3.0, 0.0}, 1.2);
  const Eigen::Vector3d F = Total(Force(*e, Flat(kRows, kCols, kW, kH), kRows, kCols));
  EXPECT_NEAR(F.y(), 0.5 * 1.2 * 1.2 * kW * kH * 9.0, 1e-13);
  EXPECT_NEAR(F.x(), 0, 1e-15);
  EXPECT_NEAR(F.z(), 0, 1e-15);
  // A wind along the cloth's plane pushes nothing.
  auto along = Wind({2.0, 0.0, -1.0}, 1.2);
  EXPECT_LT(Force(*along, Flat(kRows, kCols, kW, kH), kRows, kCols).cwiseAbs().maxCoeff(), 1e-15);
}

TEST(Wind, ClothMovingWithTheWindFeelsNothing) {
  auto e = Wind({0.4, -1.5, 0.2}, 1.2);
  Eigen::VectorXd x = Flat(kRows, kCols, kW, kH);
  const int n = kRows * kCols;
  x.segment(3 * n, n).setConstant(0.4);
  x.segment(4 * n, n).setConstant(-1.5);
  x.segment(5 * n, n).setConstant(0.2);
  EXPECT_LT(Force(*e, x, kRows, kCols).cwiseAbs().maxCoeff(), 1e-15);
}

TEST(Wind, DefaultIsStillAirDragAndZeroCoefficientIsNoEffect) {
  auto def = MakeEffect(CLOTHMPC_EFFECT_PLUGIN, nlohmann::json::object(), kRows, kCols);
  EXPECT_THAT(def->ParamNames(), ::testing::ElementsAre("velocity_x_m_per_s", "velocity_y_m_per_s",
                                                        "velocity_z_m_per_s", "drag_coefficient"));
  EXPECT_EQ(def->Params(), Eigen::Vector4d(0, 0, 0, 1.2));
  auto off = Wind({5, 5, 5}, 0.0);
  EXPECT_TRUE((Force(*off, Flat(kRows, kCols, kW, kH), kRows, kCols).array() == 0).all());
}

TEST(Wind, BlowsOnlyInItsTimeWindow) {
  auto e = MakeEffect(CLOTHMPC_EFFECT_PLUGIN, {{"velocity_y_m_per_s", 3.0}, {"t_start_s", 1.0}, {"t_end_s", 2.5}},
                      kRows, kCols);
  const Eigen::VectorXd x = Flat(kRows, kCols, kW, kH);
  e->Reset(View(x, kRows, kCols));
  EXPECT_TRUE((Force(*e, x, kRows, kCols, 0.99).array() == 0).all());
  const Eigen::VectorXd on = Force(*e, x, kRows, kCols, 1.0);
  EXPECT_NEAR(Total(on).y(), 0.5 * 1.2 * 1.2 * kW * kH * 9.0, 1e-13);
  EXPECT_EQ(Force(*e, x, kRows, kCols, 2.49), on);
  EXPECT_TRUE((Force(*e, x, kRows, kCols, 2.5).array() == 0).all());
  EXPECT_THROW(MakeEffect(CLOTHMPC_EFFECT_PLUGIN, {{"t_end_s", -1}}, kRows, kCols), InputError);
}

TEST(Wind, RefusesBadParameters) {
  EXPECT_THROW(MakeEffect(CLOTHMPC_EFFECT_PLUGIN, {{"drag_coefficient", -1}}, kRows, kCols), InputError);
  EXPECT_THROW(MakeEffect(CLOTHMPC_EFFECT_PLUGIN, {{"air_density_kg_per_m3", "x"}}, kRows, kCols),
               InputError);
  auto e = Wind({0, 1, 0}, 1.0);
  EXPECT_THAT(::clothmpc::testing::ThrownMessage<RuntimeError>(
                  [&] { e->SetParams(Eigen::Vector4d(0, 200, 0, 1)); }),
              ::testing::HasSubstr("velocity_y_m_per_s = 200; expected a number in "
                                   "[-100, 100] [m/s]"));
}

}  // namespace
}  // namespace clothmpc::effects::testing
