// effect/hem_mass: the hem's weight, on the bottom row only.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "clothmpc/common/error.h"
#include "clothmpc/effects/effect_test_harness.h"

namespace clothmpc::effects::testing {
namespace {

constexpr int kRows = 4, kCols = 5;

TEST(HemMass, TheBottomRowCarriesTheHemsWeight) {
  auto e = MakeEffect(CLOTHMPC_EFFECT_PLUGIN, {{"extra_mass_kg", 0.02}}, kRows, kCols);
  const Eigen::VectorXd x = Flat(kRows, kCols, 0.3, 0.3);
  e->Reset(View(x, kRows, kCols));
  const Eigen::VectorXd f = Force(*e, x, kRows, kCols);
  const int n = kRows * kCols;
  EXPECT_NEAR(Total(f).z(), -0.02 * 9.8, 1e-15);
  EXPECT_EQ(Total(f).x(), 0);
  EXPECT_EQ(Total(f).y(), 0);
  for (int k = 0; k < n; ++k) {
    EXPECT_EQ(f[2 * n + k], k < kCols ? -0.02 / kCols * 9.8 : 0.0) << "node " << k;
  }
  // Any state: the load does not depend on it (a weight).
  Eigen::VectorXd moved = x;
  moved.setRandom();
  EXPECT_EQ(Force(*e, moved, kRows, kCols), f);
}

TEST(HemMass, DefaultIsNoEffectAndBadMassesAreRefused) {
  auto e = MakeEffect(CLOTHMPC_EFFECT_PLUGIN, nlohmann::json::object(), kRows, kCols);
  const Eigen::VectorXd x = Flat(kRows, kCols, 0.3, 0.3);
  e->Reset(View(x, kRows, kCols));
  EXPECT_TRUE((Force(*e, x, kRows, kCols).array() == 0).all());
  EXPECT_THAT(e->ParamNames(), ::testing::ElementsAre("extra_mass_kg"));
  EXPECT_THROW(MakeEffect(CLOTHMPC_EFFECT_PLUGIN, {{"extra_mass_kg", -0.1}}, kRows, kCols), InputError);
  EXPECT_THROW(e->SetParams(Eigen::VectorXd::Constant(1, -1)), RuntimeError);
  auto g = MakeEffect(CLOTHMPC_EFFECT_PLUGIN, {{"extra_mass_kg", 1.0}, {"gravity_m_per_s2", 9.81}},
                      kRows, kCols);
  g->Reset(View(x, kRows, kCols));
  EXPECT_NEAR(Total(Force(*g, x, kRows, kCols)).z(), -9.81, 1e-14);
}

}  // namespace
}  // namespace clothmpc::effects::testing
