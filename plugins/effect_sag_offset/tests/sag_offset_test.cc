// effect/sag_offset: M Δg downwards, evenly on every node.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "clothmpc/common/error.h"
#include "clothmpc/effects/effect_test_harness.h"
#include "clothmpc/testing/thrown.h"

namespace clothmpc::effects::testing {
namespace {

constexpr int kRows = 4, kCols = 4;

TEST(SagOffset, EveryNodeGetsItsShareOfMDeltaG) {
  auto e = MakeEffect(CLOTHMPC_EFFECT_PLUGIN, {{"delta_g_m_per_s2", 0.5}, {"cloth_mass_kg", 1.6}},
                      kRows, kCols);
  const Eigen::VectorXd x = Flat(kRows, kCols, 0.3, 0.3);
  e->Reset(View(x, kRows, kCols));
  const Eigen::VectorXd f = Force(*e, x, kRows, kCols);
  const int n = kRows * kCols;
  EXPECT_NEAR(Total(f).z(), -1.6 * 0.5, 1e-15);
  for (int k = 0; k < n; ++k) {
    EXPECT_EQ(f[k], 0.0);
    EXPECT_EQ(f[n + k], 0.0);
    EXPECT_DOUBLE_EQ(f[2 * n + k], -0.1 * 0.5);  // m_i = 1.6 / 16
  }
}

TEST(SagOffset, TheMassMayComeFromTheHost) {
  auto e = MakeEffect(CLOTHMPC_EFFECT_PLUGIN, {{"delta_g_m_per_s2", -1.0}}, kRows, kCols, 0.02,
                      {{"cloth_mass_kg", 0.018}});
  const Eigen::VectorXd x = Flat(kRows, kCols, 0.3, 0.3);
  e->Reset(View(x, kRows, kCols));
  EXPECT_NEAR(Total(Force(*e, x, kRows, kCols)).z(), 0.018, 1e-15);  // lighter: upwards
}

TEST(SagOffset, AnOffsetWithoutAMassIsRefused) {
  EXPECT_THAT(::clothmpc::testing::ThrownMessage<InputError>([] {
                MakeEffect(CLOTHMPC_EFFECT_PLUGIN, {{"delta_g_m_per_s2", 0.3}}, kRows, kCols);
              }),
              ::testing::HasSubstr("effect/sag_offset: delta_g_m_per_s2 = 0.3 needs the "
                                   "cloth's mass, which the host does not know; give "
                                   "cloth_mass_kg > 0 [kg]"));
  // Zero offset needs no mass: the default is no effect.
  auto e = MakeEffect(CLOTHMPC_EFFECT_PLUGIN, nlohmann::json::object(), kRows, kCols);
  const Eigen::VectorXd x = Flat(kRows, kCols, 0.3, 0.3);
  e->Reset(View(x, kRows, kCols));
  EXPECT_TRUE((Force(*e, x, kRows, kCols).array() == 0).all());
  EXPECT_THROW(e->SetParams(Eigen::VectorXd::Constant(1, 0.1)), RuntimeError);
  EXPECT_EQ(e->Params()[0], 0.0);
  EXPECT_THROW(MakeEffect(CLOTHMPC_EFFECT_PLUGIN, {{"delta_g_m_per_s2", 99}, {"cloth_mass_kg", 1}},
                          kRows, kCols),
               InputError);
}

}  // namespace
}  // namespace clothmpc::effects::testing
