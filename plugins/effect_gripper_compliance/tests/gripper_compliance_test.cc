// effect/gripper_compliance: the static sag c m g / 2 and the dynamic one c (m/2)(g + a_z).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "clothmpc/common/error.h"
#include "clothmpc/effects/effect_test_harness.h"

namespace clothmpc::effects::testing {
namespace {

constexpr int kRows = 3, kCols = 3;
constexpr double kTs = 0.02, kC = 2e-3, kM = 0.5, kG = 9.8;

std::unique_ptr<loader::EffectComponent> Made() {
  auto e = MakeEffect(CLOTHMPC_EFFECT_PLUGIN, {{"compliance_m_per_n", kC}, {"cloth_mass_kg", kM}},
                      kRows, kCols, kTs);
  e->Reset(View(Flat(kRows, kCols, 0.3, 0.3), kRows, kCols));
  return e;
}

Eigen::Vector3d Left0() {
  const Eigen::VectorXd x0 = Flat(kRows, kCols, 0.3, 0.3);
  return mesh::NodePosition(x0, kRows * kCols, kRows * kCols - kCols);
}

TEST(GripperCompliance, AHeldCommandSagsByHalfTheWeightTimesTheCompliance) {
  auto e = Made();
  const Eigen::Vector3d L = Left0(), R = L + Eigen::Vector3d(0.3, 0, 0);
  double t = 0;
  for (int k = 0; k < 5; ++k) {
    t += kTs;
    const clothmpc_grasp out = e->TransformGrasp(Grasp(L, R), t);
    EXPECT_NEAR(out.left_W[2], L.z() - kC * kM / 2 * kG, 1e-15);
    EXPECT_NEAR(out.right_W[2], R.z() - kC * kM / 2 * kG, 1e-15);
    EXPECT_EQ(out.left_W[0], L.x());
    EXPECT_EQ(out.right_W[1], R.y());
  }
}

TEST(GripperCompliance, AnAcceleratedCommandCarriesTheInertiaToo) {
  // z(t) = z0 + ½ a t² from rest: the second divided difference is exactly a, so every step
  // (the first too: it starts from the held rest) sags by c (m/2)(g + a).
  auto e = Made();
  const double a = 3.0;
  const Eigen::Vector3d L = Left0();
  double t = 0;
  for (int k = 1; k <= 10; ++k) {
    t += kTs;
    const double z = L.z() + 0.5 * a * t * t;
    const clothmpc_grasp out =
        e->TransformGrasp(Grasp({L.x(), L.y(), z}, {L.x() + 0.3, L.y(), z}), t);
    // Step 1 sees the rest before it: (z1 - 2 z0 + z0)/h² = a/2.
    const double expected_a = k == 1 ? a / 2 : a;
    EXPECT_NEAR(out.left_W[2], z - kC * kM / 2 * (kG + expected_a), 1e-12) << k;
  }
}

TEST(GripperCompliance, RigidByDefaultAndAComplianceNeedsAMass) {
  auto rigid = MakeEffect(CLOTHMPC_EFFECT_PLUGIN, nlohmann::json::object(), kRows, kCols, kTs);
  EXPECT_EQ(rigid->info().hooks, CLOTHMPC_EFFECT_GRASP);
  rigid->Reset(View(Flat(kRows, kCols, 0.3, 0.3), kRows, kCols));
  const clothmpc_grasp in = Grasp({0.1, 0.2, 0.3}, {0.4, 0.5, 0.6});
  const clothmpc_grasp out = rigid->TransformGrasp(in, kTs);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(out.left_W[i], in.left_W[i]);
    EXPECT_EQ(out.right_W[i], in.right_W[i]);
  }
  EXPECT_THROW(MakeEffect(CLOTHMPC_EFFECT_PLUGIN, {{"compliance_m_per_n", 1e-3}}, kRows, kCols),
               InputError);
  EXPECT_THROW(MakeEffect(CLOTHMPC_EFFECT_PLUGIN, {{"compliance_m_per_n", -1e-3}, {"cloth_mass_kg", 1}},
                          kRows, kCols),
               InputError);
  EXPECT_THROW(rigid->SetParams(Eigen::VectorXd::Constant(1, 1e-3)), RuntimeError);
}

TEST(GripperCompliance, ResetStartsOverIdentically) {
  auto e = Made();
  std::vector<double> first, second;
  for (std::vector<double>* out : {&first, &second}) {
    e->Reset(View(Flat(kRows, kCols, 0.3, 0.3), kRows, kCols));
    double t = 0;
    for (int k = 1; k <= 8; ++k) {
      t += kTs;
      out->push_back(e->TransformGrasp(Grasp({0, 0, std::sin(k)}, {0.3, 0, std::cos(k)}), t).left_W[2]);
    }
  }
  EXPECT_EQ(first, second);
}

}  // namespace
}  // namespace clothmpc::effects::testing
