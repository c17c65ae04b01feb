// effect/shear: diagonal springs against their closed forms and as -∇E.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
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

TEST(Shear, MovingNodesFeelTheSpringsOfTheStepsPredictedMidpoint) {
  // The force held over a step of Ts = 0.02 s (the harness's context) is the spring force at
  // x + v Ts/2; a cloth translating at any velocity feels nothing.
  const int rows = 3, cols = 4, n = rows * cols;
  const Eigen::VectorXd rest = Flat(rows, cols, 0.3, 0.2);
  auto e = Made(rest, rows, cols);
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 0.01), speed(0.0, 0.5);
  Eigen::VectorXd x = rest;
  for (int i = 0; i < 3 * n; ++i) x[i] += noise(rng);
  for (int i = 3 * n; i < 6 * n; ++i) x[i] = speed(rng);
  Eigen::VectorXd midpoint_at_rest = x;
  midpoint_at_rest.head(3 * n) += 0.01 * x.tail(3 * n);
  midpoint_at_rest.tail(3 * n).setZero();
  const Eigen::VectorXd f = Force(*e, x, rows, cols), f_mid = Force(*e, midpoint_at_rest, rows, cols);
  EXPECT_LT((f - f_mid).cwiseAbs().maxCoeff(), 1e-13);  // the two sums round differently
  Eigen::VectorXd still = x;  // the same positions at rest feel other springs
  still.tail(3 * n).setZero();
  EXPECT_GT((f - Force(*e, still, rows, cols)).norm(), 1e-3);
  Eigen::VectorXd translating = rest;
  for (int a = 0; a < 3; ++a) translating.segment((3 + a) * n, n).setConstant(0.4 * (a + 1));
  EXPECT_LT(Force(*e, translating, rows, cols).cwiseAbs().maxCoeff(), 1e-15);
}

// One node on one diagonal spring (the other three nodes of the quad held), its force held
// over each step as the host does, integrated like Bullet's 20 symplectic substeps (position
// gain β = 21/40) or like the FEM's implicit Euler in the force (β = 1). Returns the largest
// distance from rest over `steps` steps of `ts_s`, from 1 mm along the diagonal.
double LargestExcursion(loader::EffectComponent& e, const Eigen::VectorXd& rest, double ts_s, int steps, int substeps,
                        bool at_step_start) {
  const int n = 4, node = 3;
  const double mass_kg = 0.72e-3;  // a node of the 18 g cloth at n 5
  const Eigen::Vector3d dir = (mesh::NodePosition(rest, n, 3) - mesh::NodePosition(rest, n, 0)).normalized();
  Eigen::Vector3d p = mesh::NodePosition(rest, n, node) + 1e-3 * dir, v = Eigen::Vector3d::Zero();
  double largest = 0;
  for (int k = 0; k < steps; ++k) {
    Eigen::VectorXd x = rest;
    mesh::SetNodePosition(x, n, node, p);
    // The start-of-step evaluation: the same springs at the step's first positions.
    if (!at_step_start) {
      for (int a = 0; a < 3; ++a) x[(3 + a) * n + node] = v[a];
    }
    const Eigen::VectorXd f = Force(e, x, 2, 2);
    const Eigen::Vector3d acc = Eigen::Vector3d(f[node], f[n + node], f[2 * n + node]) / mass_kg;
    const double h = ts_s / substeps;
    for (int i = 0; i < substeps; ++i) {
      v += h * acc;
      p += h * v;
    }
    largest = std::max(largest, (p - mesh::NodePosition(rest, n, node)).norm());
  }
  return largest;
}

TEST(Shear, TheHeldForceKeepsTheSpringModeBoundedForBulletAndTheFem) {
  // k 3 N/m at Ts 10 ms: ω = sqrt(k/m) = 64.5 rad/s, ω Ts = 0.65. Held from the step's start,
  // Bullet's substeps multiply the mode's phase-space area by 1 + 0.475 (ω Ts)² = 1.2 per step;
  // at the predicted midpoint by 1 − 0.025 (ω Ts)² (docs/models.md "Effects"). The FEM's integration
  // (one step, β = 1) stays bounded too while ω Ts < sqrt(2): 1.3 here at Ts 20 ms.
  const Eigen::VectorXd rest = Flat(2, 2, 0.075, 0.075);
  auto at_10ms = MakeEffect(CLOTHMPC_EFFECT_PLUGIN, {{"shear_stiffness_n_per_m", 3.0}}, 2, 2, 0.01);
  at_10ms->Reset(View(rest, 2, 2));
  const double bullet_mid = LargestExcursion(*at_10ms, rest, 0.01, 300, 20, false);
  const double bullet_start = LargestExcursion(*at_10ms, rest, 0.01, 300, 20, true);
  const double fem_mid = LargestExcursion(*at_10ms, rest, 0.01, 300, 1, false);
  std::printf("largest excursion from 1 mm over 3 s: Bullet-like %.3g m (midpoint) vs %.3g m (step start), FEM-like %.3g m\n",
              bullet_mid, bullet_start, fem_mid);
  EXPECT_LT(bullet_mid, 1.1e-3);
  EXPECT_GT(bullet_start, 1e-1);  // grew a hundredfold: unstable
  EXPECT_LT(fem_mid, 1.1e-3);
  auto at_20ms = MakeEffect(CLOTHMPC_EFFECT_PLUGIN, {{"shear_stiffness_n_per_m", 3.0}}, 2, 2, 0.02);
  at_20ms->Reset(View(rest, 2, 2));
  EXPECT_LT(LargestExcursion(*at_20ms, rest, 0.02, 300, 1, false), 1.1e-3);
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
