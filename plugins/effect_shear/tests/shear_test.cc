// effect/shear: diagonal springs against their closed forms and as -∇E.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <random>

#include <Eigen/Geometry>

#include "clothmpc/common/error.h"
#include "clothmpc/effects/effect_test_harness.h"

namespace clothmpc::effects::testing {
namespace {

constexpr double kK = 5.0;

std::unique_ptr<loader::EffectComponent> Made(const Eigen::VectorXd& rest, int rows, int cols) {
  auto e = MakeEffect(CLOTHMPC_EFFECT_PLUGIN, {{"shear_stiffness_n_per_m", kK}}, rows, cols);
  e->Reset(View(rest, rows, cols));
  return e;
}

TEST(Shear, OneStretchedDiagonalPullsBackAlongItself) {
  // One quad (2 x 2 nodes, 0.3 x 0.2): node (1,1) moved by eps along the diagonal from (0,0).
  const Eigen::VectorXd rest = Flat(2, 2, 0.3, 0.2);
  auto e = Made(rest, 2, 2);
  const Eigen::Vector3d d = (mesh::NodePosition(rest, 4, 3) - mesh::NodePosition(rest, 4, 0)).normalized();
  const double eps = 2e-3;
  Eigen::VectorXd x = rest;
  mesh::SetNodePosition(x, 4, 3, mesh::NodePosition(rest, 4, 3) + eps * d);
  const Eigen::VectorXd f = Force(*e, x, 2, 2);
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(f[a * 4 + 3], -kK * eps * d[a], 1e-15);
    EXPECT_NEAR(f[a * 4 + 0], kK * eps * d[a], 1e-15);
    EXPECT_NEAR(f[a * 4 + 1], 0.0, 1e-15);  // the other diagonal keeps its length
    EXPECT_NEAR(f[a * 4 + 2], 0.0, 1e-15);
  }
}

TEST(Shear, ASimpleShearLoadsBothDiagonalsOppositely) {
  // A unit-square quad sheared by x += γ z: the diagonals become sqrt(1 + (1 ± γ)²).
  const Eigen::VectorXd rest = Flat(2, 2, 1.0, 1.0);
  auto e = Made(rest, 2, 2);
  const double g = 0.05;
  Eigen::VectorXd x = rest;
  for (int k = 0; k < 4; ++k) x[k] += g * x[2 * 4 + k];
  const Eigen::VectorXd f = Force(*e, x, 2, 2);
  const double l_long = std::sqrt(1 + (1 + g) * (1 + g)), l_short = std::sqrt(1 + (1 - g) * (1 - g));
  const double L0 = std::sqrt(2.0);
  // Node (1,1) = 3 on the long diagonal from node 0: F = -k (l - L0) (1 + γ, 0, 1)/l.
  EXPECT_NEAR(f[3], -kK * (l_long - L0) * (1 + g) / l_long, 1e-14);
  EXPECT_NEAR(f[8 + 3], -kK * (l_long - L0) * 1 / l_long, 1e-14);
  // Node (1,0) = 2 on the short diagonal from node 1: d = (-(1 - γ), 0, 1).
  EXPECT_NEAR(f[2], kK * (l_short - L0) * (1 - g) / l_short, 1e-14);
  EXPECT_NEAR(f[8 + 2], -kK * (l_short - L0) / l_short, 1e-14);
}

TEST(Shear, RigidMotionsFeelNothingAndTheForcesAreInternal) {
  const int rows = 4, cols = 5, n = rows * cols;
  const Eigen::VectorXd rest = Flat(rows, cols, 0.3, 0.3);
  auto e = Made(rest, rows, cols);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(1.1, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  Eigen::VectorXd x = rest;
  for (int k = 0; k < n; ++k) mesh::SetNodePosition(x, n, k, R * mesh::NodePosition(rest, n, k) + Eigen::Vector3d(1, 0, -2));
  EXPECT_LT(Force(*e, x, rows, cols).cwiseAbs().maxCoeff(), 1e-13);
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.01);
  for (int i = 0; i < 3 * n; ++i) x[i] = rest[i] + noise(rng);
  const Eigen::VectorXd f = Force(*e, x, rows, cols);
  EXPECT_LT(Total(f).norm(), 1e-14);
  Eigen::Vector3d torque = Eigen::Vector3d::Zero();
  for (int k = 0; k < n; ++k) {
    torque += mesh::NodePosition(x, n, k).cross(Eigen::Vector3d(f[k], f[n + k], f[2 * n + k]));
  }
  EXPECT_LT(torque.norm(), 1e-14);  // central forces
}

TEST(Shear, TheForceIsMinusTheGradientOfTheSpringEnergy) {
  const int rows = 3, cols = 4, n = rows * cols;
  const Eigen::VectorXd rest = Flat(rows, cols, 0.3, 0.2);
  auto e = Made(rest, rows, cols);
  auto energy = [&](const Eigen::VectorXd& x) {
    double E = 0;
    for (int r = 0; r + 1 < rows; ++r)
      for (int c = 0; c + 1 < cols; ++c)
        for (auto [a, b] : {std::pair<int, int>{r * cols + c, (r + 1) * cols + c + 1},
                            std::pair<int, int>{r * cols + c + 1, (r + 1) * cols + c}}) {
          const double L0 = (mesh::NodePosition(rest, n, a) - mesh::NodePosition(rest, n, b)).norm();
          const double L = (mesh::NodePosition(x, n, a) - mesh::NodePosition(x, n, b)).norm();
          E += 0.5 * kK * (L - L0) * (L - L0);
        }
    return E;
  };
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 0.02);
  Eigen::VectorXd x = rest;
  for (int i = 0; i < 3 * n; ++i) x[i] += noise(rng);
  const Eigen::VectorXd f = Force(*e, x, rows, cols);
  const double h = 1e-6;
  for (int i = 0; i < 3 * n; ++i) {
    Eigen::VectorXd xp = x, xm = x;
    xp[i] += h;
    xm[i] -= h;
    EXPECT_NEAR(f[i], -(energy(xp) - energy(xm)) / (2 * h), 1e-7) << i;
  }
}

TEST(Shear, DefaultIsNoEffectAndBadStiffnessIsRefused) {
  const Eigen::VectorXd rest = Flat(3, 3, 0.3, 0.3);
  auto e = MakeEffect(CLOTHMPC_EFFECT_PLUGIN, nlohmann::json::object(), 3, 3);
  e->Reset(View(rest, 3, 3));
  Eigen::VectorXd x = rest;
  x.head(27) *= 1.3;
  EXPECT_TRUE((Force(*e, x, 3, 3).array() == 0).all());
  EXPECT_THROW(MakeEffect(CLOTHMPC_EFFECT_PLUGIN, {{"shear_stiffness_n_per_m", -3}}, 3, 3), InputError);
  EXPECT_THROW(Force(*MakeEffect(CLOTHMPC_EFFECT_PLUGIN, {{"shear_stiffness_n_per_m", 1}}, 3, 3), x, 3, 3),
               RuntimeError);
}

}  // namespace
}  // namespace clothmpc::effects::testing
