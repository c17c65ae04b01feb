// The FEM cloth driven by a grasp whose width wobbles as a measured mesh's corners do: held at
// the rigid piece's width, every step's projection meets its tolerance; given as it is, the
// stretched steps cannot (docs/models.md, "A grasp it cannot follow").
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include <Eigen/Geometry>

#include "clothmpc/mesh/mesh.h"
#include "fem_cloth.h"
#include "rigid_grasp.h"

namespace clothmpc::fem_som {
namespace {

TEST(RigidGrasp, AGraspWithinTheToleranceIsLeftBitForBit) {
  Eigen::Vector3d l(0.1, -0.4, 0.2), r(0.4, -0.4, 0.2000001);
  const Eigen::Vector3d l0 = l, r0 = r;
  EXPECT_FALSE(HoldGraspWidth(l, r, (r - l).norm() * (1 + 1e-12)));
  EXPECT_EQ(l, l0);
  EXPECT_EQ(r, r0);
  // Outside it, both corners move along their line about the midpoint.
  EXPECT_TRUE(HoldGraspWidth(l, r, 0.25));
  EXPECT_NEAR((r - l).norm(), 0.25, 1e-15);
  EXPECT_LT(((l + r) / 2 - (l0 + r0) / 2).norm(), 1e-15);
  EXPECT_LT((r - l).normalized().cross((r0 - l0).normalized()).norm(), 1e-12);
}

struct Outcome {
  double worst_error_percent = 0;
  int steps_at_max_iterations = 0;
};

// 300 steps of 20 ms: the grasp swings sideways, and its width wobbles by up to ±1 cm (the
// segmentation noise of the real recordings: 0.271–0.307 m for a 0.296 m piece).
Outcome Drive(bool hold) {
  const int n = 10, N = n * n;
  const mesh::Grid g{n, n};
  const Eigen::VectorXd x0 = mesh::InitialStateFromLowerCorners(g, {-0.15, -0.4, -0.05}, {0.15, -0.4, -0.05});
  FemParameters p;
  FemCloth fem(n, n, x0.head(3 * N), {N - n, N - 1}, p);
  const Eigen::Vector3d l0(x0[N - n], x0[2 * N - n], x0[3 * N - n]), r0(x0[N - 1], x0[2 * N - 1], x0[3 * N - 1]);
  const double width = (r0 - l0).norm();
  std::mt19937_64 gen(3);
  std::uniform_real_distribution<double> wobble(-0.01, 0.01);
  Outcome o;
  for (int k = 1; k <= 300; ++k) {
    const Eigen::Vector3d shift(0.1 * std::sin(0.05 * k), 0.03 * std::sin(0.11 * k), 0);
    const Eigen::Vector3d dir = (r0 - l0) / width;
    Eigen::Vector3d l = l0 + shift - 0.5 * wobble(gen) * dir, r = r0 + shift + 0.5 * wobble(gen) * dir;
    if (hold) HoldGraspWidth(l, r, width);
    Eigen::VectorXd t(6);
    t << l, r;
    fem.Step(t, 0.02, {});
    o.worst_error_percent = std::max(o.worst_error_percent, fem.MaxConstraintErrorPercent());
    o.steps_at_max_iterations += fem.last_projection_iterations() >= p.max_projection_iterations;
  }
  return o;
}

TEST(RigidGrasp, HeldAtTheRigidWidthEveryStepMeetsTheProjectionTolerance) {
  const Outcome held = Drive(true);
  EXPECT_LE(held.worst_error_percent, 0.1 + 1e-9);
  EXPECT_EQ(held.steps_at_max_iterations, 0);
  // As given, the stretched steps have no solution: the projection ends outside its tolerance.
  const Outcome raw = Drive(false);
  EXPECT_GT(raw.worst_error_percent, 1.0);
  EXPECT_GT(raw.steps_at_max_iterations, 0);
}

}  // namespace
}  // namespace clothmpc::fem_som
