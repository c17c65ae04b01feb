// effect/bending against F = -k_b DᵀD (x - x_rest) in closed form and as -∇E.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <random>

#include <Eigen/Geometry>

#include "clothmpc/common/error.h"
#include "clothmpc/effects/effect_test_harness.h"

namespace clothmpc::effects::testing {
namespace {

constexpr int kRows = 5, kCols = 6;
constexpr double kK = 3.0;
const int kN = kRows * kCols;

std::unique_ptr<loader::EffectComponent> Made(const Eigen::VectorXd& rest, double k = kK) {
  auto e = MakeEffect(CLOTHMPC_EFFECT_PLUGIN, {{"bending_stiffness_n_per_m", k}}, kRows, kCols);
  e->Reset(View(rest, kRows, kCols));
  return e;
}

// E = ½ k Σ (second differences of x - rest)², by its definition.
double Energy(const Eigen::VectorXd& x, const Eigen::VectorXd& rest) {
  double e = 0;
  for (int a = 0; a < 3; ++a) {
    auto d = [&](int r, int c) { return x[a * kN + r * kCols + c] - rest[a * kN + r * kCols + c]; };
    for (int r = 0; r < kRows; ++r)
      for (int c = 1; c + 1 < kCols; ++c) e += std::pow(d(r, c - 1) - 2 * d(r, c) + d(r, c + 1), 2);
    for (int c = 0; c < kCols; ++c)
      for (int r = 1; r + 1 < kRows; ++r) e += std::pow(d(r - 1, c) - 2 * d(r, c) + d(r + 1, c), 2);
  }
  return 0.5 * kK * e;
}

TEST(Bending, OneDisplacedNodeGivesTheStencilOfDTransposeD) {
  const Eigen::VectorXd rest = Flat(kRows, kCols, 0.3, 0.2);
  auto e = Made(rest);
  Eigen::VectorXd x = rest;
  const int r = 2, c = 2, k = r * kCols + c;
  const double delta = 1e-3;
  x[kN + k] += delta;  // along y, out of the plane
  const Eigen::VectorXd f = Force(*e, x, kRows, kCols);
  const Eigen::VectorXd fy = f.segment(kN, kN);
  EXPECT_NEAR(fy[k], -kK * 12 * delta, 1e-15);           // (1 + 4 + 1) per direction
  EXPECT_NEAR(fy[k - 1], kK * 4 * delta, 1e-15);         // row neighbours
  EXPECT_NEAR(fy[k + 1], kK * 4 * delta, 1e-15);
  EXPECT_NEAR(fy[k + kCols], kK * 4 * delta, 1e-15);     // column neighbours
  EXPECT_NEAR(fy[k - 2], -kK * delta, 1e-15);            // two away
  EXPECT_NEAR(fy[k + 2 * kCols], -kK * delta, 1e-15);
  EXPECT_NEAR(fy[k + kCols + 1], 0.0, 1e-15);            // diagonal: no stencil
  EXPECT_NEAR(fy.sum(), 0.0, 1e-15);                     // internal: no net force
  EXPECT_EQ(f.head(kN).cwiseAbs().maxCoeff(), 0.0);
}

TEST(Bending, RigidMotionsAndUniformStretchOfAFlatRestShapeFeelNothing) {
  const Eigen::VectorXd rest = Flat(kRows, kCols, 0.3, 0.2);
  auto e = Made(rest);
  const Eigen::Matrix3d R =
      (Eigen::AngleAxisd(0.7, Eigen::Vector3d(0.3, -1, 0.5).normalized())).toRotationMatrix();
  const Eigen::Matrix3d S = 1.1 * R;  // turned and stretched
  Eigen::VectorXd x = rest;
  for (int k = 0; k < kN; ++k) {
    const Eigen::Vector3d p = S * mesh::NodePosition(rest, kN, k) + Eigen::Vector3d(0.2, -0.1, 0.4);
    mesh::SetNodePosition(x, kN, k, p);
  }
  EXPECT_LT(Force(*e, x, kRows, kCols).cwiseAbs().maxCoeff(), 1e-13);
}

TEST(Bending, TheForceIsMinusTheGradientOfTheCurvatureEnergy) {
  const Eigen::VectorXd rest = Flat(kRows, kCols, 0.3, 0.2);
  auto e = Made(rest);
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.01);
  Eigen::VectorXd x = rest;
  for (int i = 0; i < 3 * kN; ++i) x[i] += noise(rng);
  const Eigen::VectorXd f = Force(*e, x, kRows, kCols);
  const double h = 1e-6;  // E is quadratic: central differences are exact to round-off
  for (int i = 0; i < 3 * kN; ++i) {
    Eigen::VectorXd xp = x, xm = x;
    xp[i] += h;
    xm[i] -= h;
    EXPECT_NEAR(f[i], -(Energy(xp, rest) - Energy(xm, rest)) / (2 * h), 1e-8) << i;
  }
}

TEST(Bending, DefaultIsNoEffectAndBadStiffnessIsRefused) {
  const Eigen::VectorXd rest = Flat(kRows, kCols, 0.3, 0.2);
  auto e = MakeEffect(CLOTHMPC_EFFECT_PLUGIN, nlohmann::json::object(), kRows, kCols);
  e->Reset(View(rest, kRows, kCols));
  Eigen::VectorXd x = rest;
  x.setRandom();
  EXPECT_TRUE((Force(*e, x, kRows, kCols).array() == 0).all());
  EXPECT_THROW(MakeEffect(CLOTHMPC_EFFECT_PLUGIN, {{"bending_stiffness_n_per_m", -1}}, kRows, kCols),
               InputError);
  EXPECT_THROW(e->SetParams(Eigen::VectorXd::Constant(1, -2)), RuntimeError);
}

}  // namespace
}  // namespace clothmpc::effects::testing
