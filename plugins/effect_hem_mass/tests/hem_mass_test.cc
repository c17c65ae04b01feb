// effect/hem_mass: extra point mass on the bottom row only, through the mass hook (weight and
// inertia are the model's: see the FEM and Bullet SOM tests for set_node_mass).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "clothmpc/common/error.h"
#include "clothmpc/effects/effect_test_harness.h"

namespace clothmpc::effects::testing {
namespace {

constexpr int kRows = 4, kCols = 5;

TEST(HemMass, TheBottomRowCarriesTheHemAsPointMasses) {
  auto e = MakeEffect(CLOTHMPC_EFFECT_PLUGIN, {{"extra_mass_kg", 0.02}}, kRows, kCols);
  EXPECT_EQ(e->info().hooks, CLOTHMPC_EFFECT_MASS);  // no force: the model's gravity acts on the mass
  const int n = kRows * kCols;
  Eigen::VectorXd m = Eigen::VectorXd::Constant(n, 0.5);  // adds into the sum so far
  e->AddNodeMass(kRows, kCols, m);
  for (int k = 0; k < n; ++k) EXPECT_DOUBLE_EQ(m[k], k < kCols ? 0.5 + 0.02 / kCols : 0.5) << "node " << k;
  EXPECT_NEAR(m.sum() - 0.5 * n, 0.02, 1e-15);
  // The masses follow the parameter.
  e->SetParams(Eigen::VectorXd::Constant(1, 0.01));
  Eigen::VectorXd m2 = Eigen::VectorXd::Zero(n);
  e->AddNodeMass(kRows, kCols, m2);
  EXPECT_NEAR(m2.sum(), 0.01, 1e-15);
}

TEST(HemMass, DefaultIsNoEffectAndBadMassesAreRefused) {
  auto e = MakeEffect(CLOTHMPC_EFFECT_PLUGIN, nlohmann::json::object(), kRows, kCols);
  Eigen::VectorXd m = Eigen::VectorXd::Zero(kRows * kCols);
  e->AddNodeMass(kRows, kCols, m);
  EXPECT_TRUE((m.array() == 0).all());
  EXPECT_THAT(e->ParamNames(), ::testing::ElementsAre("extra_mass_kg"));
  EXPECT_THROW(MakeEffect(CLOTHMPC_EFFECT_PLUGIN, {{"extra_mass_kg", -0.1}}, kRows, kCols), InputError);
  EXPECT_THROW(e->SetParams(Eigen::VectorXd::Constant(1, -1)), RuntimeError);
  Eigen::VectorXd wrong = Eigen::VectorXd::Zero(3);
  EXPECT_THROW(e->AddNodeMass(kRows, kCols, wrong), RuntimeError);  // the buffer's length is checked
}

}  // namespace
}  // namespace clothmpc::effects::testing
