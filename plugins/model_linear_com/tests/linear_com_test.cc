// Tests of model/linear_com: the matrices against hand-computed ones, stability, the rest shape
// (super-elastic problem, paper Sec. III-A), the local frame, the LUT, and the C vtable.
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Eigenvalues>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "clothmpc/sdk/abi.h"
#include "clothmpc/sdk/plugin.h"
#include "clothmpc/testing/plugin_library.h"
#include "clothmpc/testing/thrown.h"
#include "linear_cloth_model.h"
#include "lut_n4_ts002.h"

namespace clothmpc::linear_com {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using clothmpc::testing::ThrownMessage;

// ---------------------------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------------------------

// The authors' data pack: $CLOTHMPC_DATA, else <source>/../shared/data.
fs::path DataPack() {
  if (const char* env = std::getenv("CLOTHMPC_DATA"); env != nullptr && *env != '\0') {
    return env;
  }
  return fs::path(CLOTHMPC_SOURCE_DIR) / ".." / "shared" / "data";
}

fs::path LutPath() { return (DataPack() / "model" / "ThetaMdl_LUT.csv").lexically_normal(); }

// Tests that read the data pack FAIL (never skip) when it is absent: it is present here and
// in CI, so its absence is a broken setup.
class WithDataPack : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(fs::is_regular_file(LutPath()))
        << "the authors' data pack is missing: " << LutPath()
        << " does not exist (set CLOTHMPC_DATA to the data folder)";
  }
};

mesh::CornerPair UpperCorners(const LinearClothModel& model) {
  const int n = model.num_nodes();
  mesh::CornerPair c;
  c.left_W = mesh::NodePosition(model.state(), n, model.grid().upper_left());
  c.right_W = mesh::NodePosition(model.state(), n, model.grid().upper_right());
  return c;
}

Eigen::Matrix3d Yaw(double rad) {
  return Eigen::AngleAxisd(rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

const std::string kExplicitHint =
    "give stiffness_n_per_m [kx, ky, kz] (N/m, <= 0), damping_n_s_per_m [bx, by, bz] "
    "(N s/m, <= 0) and delta_l0z_m (m, >= 0) in the model entry";
const std::string kLutRows =
    "(4, 0.01), (4, 0.015), (4, 0.02), (4, 0.025), (7, 0.01), (7, 0.015), (7, 0.02), (7, 0.025)";

// ---------------------------------------------------------------------------------------------
// Matrices (docs/method.md §1.4)
// ---------------------------------------------------------------------------------------------

// A 3x3 mesh, Ts = 0.01 s, m = 0.1 kg (Ts/m = 0.1), k = (-10, -20, -30) N/m,
// b = (-1, -2, -3) N s/m, Δl0z = 0.05 m, g = 9.8, rest shape = the flat square of side 0.2 m
// centred at the origin (x = -0.1, 0, 0.1 per column; z = -0.1, 0, 0.1 per row). Nodes:
//   6 7 8      (kUL = 6, kUR = 8)
//   3 4 5
//   0 1 2      (lower corners 0, 2)
TEST(LinearComMatrices, ThreeByThreeAgainstHandComputedMatrices) {
  Physics physics;
  physics.ts_s = 0.01;
  physics.mass_kg = 0.1;
  physics.gravity_m_per_s2 = 9.8;
  Params params;
  params.stiffness_n_per_m = {-10, -20, -30};
  params.damping_n_s_per_m = {-1, -2, -3};
  params.delta_l0z_m = 0.05;
  LinearClothModel model({3, 3}, physics, params, {});
  model.ResetFlat(0.2);
  const LinearMatrices& m = model.matrices();
  const int N = 9;

  // L~: the 4-neighbour Laplacian with rows 6 and 8 (the grasped corners) zeroed, by hand.
  Eigen::MatrixXd Lt(9, 9);
  Lt << 2, -1, 0, -1, 0, 0, 0, 0, 0,   //
      -1, 3, -1, 0, -1, 0, 0, 0, 0,    //
      0, -1, 2, 0, 0, -1, 0, 0, 0,     //
      -1, 0, 0, 3, -1, 0, -1, 0, 0,    //
      0, -1, 0, -1, 4, -1, 0, -1, 0,   //
      0, 0, -1, 0, -1, 3, 0, 0, -1,    //
      0, 0, 0, 0, 0, 0, 0, 0, 0,       //
      0, 0, 0, 0, -1, 0, -1, 3, -1,    //
      0, 0, 0, 0, 0, 0, 0, 0, 0;
  // The x velocity-velocity block I + (Ts/m) bx L~ = I - 0.1 L~, rows 6, 8 all zero because
  // the controlled velocities are always 0; written out by hand.
  Eigen::MatrixXd Dx(9, 9);
  Dx << 0.8, 0.1, 0, 0.1, 0, 0, 0, 0, 0,      //
      0.1, 0.7, 0.1, 0, 0.1, 0, 0, 0, 0,      //
      0, 0.1, 0.8, 0, 0, 0.1, 0, 0, 0,        //
      0.1, 0, 0, 0.7, 0.1, 0, 0.1, 0, 0,      //
      0, 0.1, 0, 0.1, 0.6, 0.1, 0, 0.1, 0,    //
      0, 0, 0.1, 0, 0.1, 0.7, 0, 0, 0.1,      //
      0, 0, 0, 0, 0, 0, 0, 0, 0,              //
      0, 0, 0, 0, 0.1, 0, 0.1, 0.7, 0.1,      //
      0, 0, 0, 0, 0, 0, 0, 0, 0;
  // y, z: I - 0.2 L~ and I - 0.3 L~ with rows 6, 8 zeroed.
  Eigen::MatrixXd Dy = Eigen::MatrixXd::Identity(9, 9) - 0.2 * Lt;
  Eigen::MatrixXd Dz = Eigen::MatrixXd::Identity(9, 9) - 0.3 * Lt;
  for (int r : {6, 8}) {
    Dy.row(r).setZero();
    Dz.row(r).setZero();
  }
  // Position-velocity block: Ts I = 0.01 I, but 0 in rows 6, 8 (controlled positions move by u).
  Eigen::MatrixXd P = 0.01 * Eigen::MatrixXd::Identity(9, 9);
  P(6, 6) = 0.0;
  P(8, 8) = 0.0;

  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(54, 54);
  A.topLeftCorner(27, 27).setIdentity();
  for (int a = 0; a < 3; ++a) A.block(a * N, 27 + a * N, N, N) = P;
  // (Ts/m) k_a L~ = -1, -2, -3 times L~.
  A.block(27, 0, N, N) = -1.0 * Lt;
  A.block(36, 9, N, N) = -2.0 * Lt;
  A.block(45, 18, N, N) = -3.0 * Lt;
  A.block(27, 27, N, N) = Dx;
  A.block(36, 36, N, N) = Dy;
  A.block(45, 45, N, N) = Dz;

  // Tolerance 1e-12: entries are O(1) sums of a few products of decimal constants.
  ASSERT_EQ(m.A.rows(), 54);
  ASSERT_EQ(m.A.cols(), 54);
  EXPECT_LE((m.A - A).cwiseAbs().maxCoeff(), 1e-12);
  // A few entries spelled out: centre node x-velocity row, top-middle (free) node, corners.
  EXPECT_NEAR(m.A(27 + 4, 4), -4.0, 1e-12);       // (Ts/m) kx deg(4) = 0.1 * -10 * 4
  EXPECT_NEAR(m.A(27 + 4, 1), 1.0, 1e-12);        // pulled by neighbour 1
  EXPECT_NEAR(m.A(45 + 7, 18 + 6), 3.0, 1e-12);   // free node 7 pulled by grasped node 6 (z)
  EXPECT_NEAR(m.A(7, 27 + 7), 0.01, 1e-15);       // free position integrates its velocity
  EXPECT_EQ(m.A(6, 27 + 6), 0.0);                 // controlled position ignores its velocity
  EXPECT_EQ(m.A.row(27 + 8).cwiseAbs().sum(), 0.0);  // controlled velocity row is all zeros

  // B: B[cc[i], i] = 1 with cc = [6, 8, 15, 17, 24, 26].
  Eigen::MatrixXd B = Eigen::MatrixXd::Zero(54, 6);
  B(6, 0) = B(8, 1) = B(15, 2) = B(17, 3) = B(24, 4) = B(26, 5) = 1.0;
  EXPECT_EQ(m.B, B);

  // f: s = L p̄ with p̄ lifted by 0.05 below the top row (z = -0.05, 0.05, 0.1 per row):
  //   s_x = [-0.1, 0, 0.1] per row -> f_x = -(kx/m) s_x = 100 s_x; s_y = 0;
  //   s_z = -0.1 (row 0), 0.05 (row 1), 0.05 (row 2) -> f_z = 300 s_z - 9.8;
  //   the controlled velocities (nodes 6, 8) are 0.
  Eigen::VectorXd f = Eigen::VectorXd::Zero(54);
  const double fx[9] = {-10, 0, 10, -10, 0, 10, 0, 0, 0};
  const double fz[9] = {-39.8, -39.8, -39.8, 5.2, 5.2, 5.2, 0, 5.2, 0};
  for (int k = 0; k < 9; ++k) {
    f[27 + k] = fx[k];
    f[45 + k] = fz[k];
  }
  // Tolerance 1e-11: 300 x (rounding of 0.1-spaced coordinates, ~1e-17) plus 9.8.
  EXPECT_LE((m.f - f).cwiseAbs().maxCoeff(), 1e-11);

  // C picks [xL, xR, yL, yR, zL, zR] of nodes 0 and 2.
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(6, 54);
  C(0, 0) = C(1, 2) = C(2, 9) = C(3, 11) = C(4, 18) = C(5, 20) = 1.0;
  EXPECT_EQ(m.C, C);

  // At rest (p = p̄ unlifted, v = 0), one free-node velocity update is pure gravity plus the
  // Δl0z pull: v+ = Ts (300 * 0.05 - 9.8) = 0.052 m/s for row 1 (exact arithmetic).
  Eigen::VectorXd next(54);
  model.AdvanceLocal(model.state(), Vector6d::Zero(), nullptr, next);
  EXPECT_NEAR(next[45 + 4], 0.01 * 5.2, 1e-12);
  EXPECT_NEAR(next[45 + 0], -0.01 * 9.8, 1e-12);  // row 0: only gravity at the unlifted rest
}

// Non-square meshes: kUL = N - n_cols, kUR = N - 1; lower corners 0 and n_cols - 1.
TEST(LinearComMatrices, NonSquareMeshUsesNColsForCorners) {
  Physics physics;
  physics.ts_s = 0.02;
  LinearClothModel model({3, 4}, physics, LutN4Ts002(), {});
  model.ResetFlat(0.3);
  const LinearMatrices& m = model.matrices();
  const int N = 12;
  EXPECT_EQ(ControlledCoordinates({3, 4}), (std::array<int, 6>{8, 11, 20, 23, 32, 35}));
  EXPECT_EQ(OutputCoordinates({3, 4}), (std::array<int, 6>{0, 3, 12, 15, 24, 27}));
  const std::array<int, 6> cc = ControlledCoordinates({3, 4});
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(m.B(cc[i], i), 1.0);
    EXPECT_EQ(m.A.row(3 * N + cc[i]).cwiseAbs().sum(), 0.0);
    EXPECT_EQ(m.f[3 * N + cc[i]], 0.0);
  }
  EXPECT_EQ(m.B.sum(), 6.0);
  // Node 5 (row 1, column 1) has 4 neighbours; node 3 (lower right corner) has 2.
  const Eigen::MatrixXd L = GridLaplacian({3, 4});
  EXPECT_EQ(L(5, 5), 4.0);
  EXPECT_EQ(L(3, 3), 2.0);
  EXPECT_EQ(L(3, 2), -1.0);
  EXPECT_EQ(L(3, 7), -1.0);
  // Rows of L sum to 0 (a Laplacian), exactly in integers.
  EXPECT_EQ(L.rowwise().sum().cwiseAbs().maxCoeff(), 0.0);
}

// The sparse update used by Step() equals the dense A x + B u + Ts f (+ (Ts/m) F).
TEST(LinearComMatrices, SparseAdvanceEqualsDenseUpdate) {
  Physics physics;
  physics.ts_s = 0.02;
  LinearClothModel model({7, 7}, physics, LutN4Ts002(), {});
  model.ResetFlat(0.3);
  const int N = 49;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> d(-0.2, 0.2);
  Eigen::VectorXd x(6 * N), F(3 * N);
  for (int i = 0; i < x.size(); ++i) x[i] = d(rng);
  for (int i = 0; i < F.size(); ++i) F[i] = d(rng);
  Vector6d u;
  for (int i = 0; i < 6; ++i) u[i] = d(rng) * 0.05;
  const LinearMatrices& m = model.matrices();
  Eigen::VectorXd dense = m.A * x + m.B * u + physics.ts_s * m.f;
  for (int a = 0; a < 3; ++a) {
    for (int k = 0; k < N; ++k) {
      if (k == 42 || k == 48) continue;  // grasped corners feel no force
      dense[3 * N + a * N + k] += physics.ts_s / physics.mass_kg * F[a * N + k];
    }
  }
  Eigen::VectorXd sparse(6 * N);
  model.AdvanceLocal(x, u, &F, sparse);
  // 1e-12: the same sums in a different order, entries O(10).
  EXPECT_LE((sparse - dense).cwiseAbs().maxCoeff(), 1e-12);
}

// ---------------------------------------------------------------------------------------------
// Stability
// ---------------------------------------------------------------------------------------------

TEST(LinearComStability, SpectralRadiusForLutLikeParameters) {
  Physics physics;
  physics.ts_s = 0.02;
  LinearClothModel model({4, 4}, physics, LutN4Ts002(), {});
  model.ResetFlat(0.3);
  const Eigen::MatrixXd& A = model.matrices().A;
  const int N = 16;
  const Eigen::VectorXcd all = Eigen::EigenSolver<Eigen::MatrixXd>(A, false).eigenvalues();
  const double rho = all.cwiseAbs().maxCoeff();
  // The controlled positions are integrators (λ = 1, 6 of them); 1e-9 covers the rounding of
  // the eigen-decomposition of a 96 x 96 matrix.
  EXPECT_LE(rho, 1.0 + 1e-9);
  int unit = 0;
  for (Eigen::Index i = 0; i < all.size(); ++i) unit += std::abs(all[i] - 1.0) < 1e-9 ? 1 : 0;
  EXPECT_EQ(unit, 6);

  // The free part (A without the 6 controlled positions and 6 controlled velocities) is
  // strictly stable. Measured: ρ_free = 0.993131 (ρ(A) = 1 from the integrators). The margin
  // 1e-3 is below 1 - 0.993131 and far above the rounding of the eigenvalues.
  std::vector<int> free;
  const std::array<int, 6> cc = ControlledCoordinates({4, 4});
  for (int i = 0; i < 6 * N; ++i) {
    bool controlled = false;
    for (int c : cc) controlled = controlled || i == c || i == 3 * N + c;
    if (!controlled) free.push_back(i);
  }
  ASSERT_EQ(free.size(), 84u);
  Eigen::MatrixXd Af(84, 84);
  for (int r = 0; r < 84; ++r) {
    for (int c = 0; c < 84; ++c) Af(r, c) = A(free[r], free[c]);
  }
  const double rho_free =
      Eigen::EigenSolver<Eigen::MatrixXd>(Af, false).eigenvalues().cwiseAbs().maxCoeff();
  EXPECT_LT(rho_free, 1.0 - 1e-3);
  EXPECT_NEAR(rho_free, 0.993131, 1e-6);  // regression pin; eigenvalue rounding is ~1e-12
  std::printf("spectral radius: A %.12f, free part %.12f\n", rho, rho_free);
}

// ---------------------------------------------------------------------------------------------
// Rest shape and the super-elastic problem (paper Sec. III-A; docs/method.md §1.3)
// ---------------------------------------------------------------------------------------------

// Holds the upper corners of a flat 4x4 cloth of side 0.3 m (lower corners at z = -0.15 m)
// and steps until the state stops changing. Returns the steady state.
Eigen::VectorXd HangToSteadyState(double delta_l0z_m, int* steps_taken) {
  Physics physics;
  physics.ts_s = 0.02;
  Params params = LutN4Ts002();
  params.delta_l0z_m = delta_l0z_m;
  LinearClothModel model({4, 4}, physics, params, {});
  model.ResetFlat(0.3);
  const mesh::CornerPair hold = UpperCorners(model);
  int steps = 0;
  for (; steps < 20000; ++steps) {
    const Eigen::VectorXd before = model.state();
    model.Step(hold, 0.02);
    if ((model.state() - before).cwiseAbs().maxCoeff() < 1e-13) break;
  }
  *steps_taken = steps;
  return model.state();
}

TEST(LinearComRestShape, DeltaL0zCorrectsTheSagUnderGravity) {
  const int N = 16;
  int steps_plain = 0, steps_lifted = 0;
  const Eigen::VectorXd plain = HangToSteadyState(0.0, &steps_plain);
  const Eigen::VectorXd lifted = HangToSteadyState(LutN4Ts002().delta_l0z_m, &steps_lifted);
  ASSERT_LT(steps_plain, 20000) << "no steady state without Δl0z";
  ASSERT_LT(steps_lifted, 20000) << "no steady state with Δl0z";

  const double flat_z = -0.15;
  const double sag_plain_L = flat_z - plain[2 * N + 0];
  const double sag_plain_R = flat_z - plain[2 * N + 3];
  const double sag_lifted_L = flat_z - lifted[2 * N + 0];
  const double sag_lifted_R = flat_z - lifted[2 * N + 3];
  std::printf("sag of the lower corners: Δl0z = 0: %.9f m; Δl0z = %.6f: %.9f m (%d, %d steps)\n",
              sag_plain_L, LutN4Ts002().delta_l0z_m, sag_lifted_L, steps_plain, steps_lifted);
  // Measured: with Δl0z = 0 the lower corners sag 0.0795656 m below the flat rest height (the
  // super-elastic problem: 8 cm on a 30 cm cloth); with the LUT Δl0z = 0.0709543 m they sag
  // 0.0086114 m. Pinned to 1e-6 m: the stop criterion (1e-13 m per step, ρ_free = 0.9931)
  // leaves < 1e-10 m, so 1e-6 only guards against a change of the model.
  EXPECT_NEAR(sag_plain_L, 0.0795656, 1e-6);
  EXPECT_NEAR(sag_lifted_L, 0.0086114, 1e-6);
  EXPECT_GT(sag_plain_L, 0.05);
  EXPECT_LT(std::abs(sag_lifted_L), 0.2 * sag_plain_L);
  // docs/method.md §1.3: Δl0z shifts the hanging shape up by exactly Δl0z (every row below the
  // top is lifted in p̄, so p - p̄ and hence every force is unchanged); the top row stays.
  for (int k = 0; k < N; ++k) {
    const double shift = k < 12 ? LutN4Ts002().delta_l0z_m : 0.0;
    EXPECT_NEAR(lifted[2 * N + k] - plain[2 * N + k], shift, 1e-9) << "node " << k;
  }
  // Independent check of the stepping: the fixed point of x = A x + Ts f with the corners held,
  // solved directly on the free coordinates: (I - A_ff) x_f = A_fc x_c + Ts f_f.
  {
    Physics physics;
    physics.ts_s = 0.02;
    LinearClothModel model({4, 4}, physics, LutN4Ts002(), {});
    model.ResetFlat(0.3);
    const LinearMatrices& m = model.matrices();
    const Eigen::MatrixXd I_minus_A = Eigen::MatrixXd::Identity(96, 96) - m.A;
    // Rows of the controlled coordinates: x_c = x_c(0) (positions), v_c = 0.
    Eigen::MatrixXd M = I_minus_A;
    Eigen::VectorXd rhs = physics.ts_s * m.f;
    for (int c : ControlledCoordinates({4, 4})) {
      M.row(c).setZero();
      M(c, c) = 1.0;
      rhs[c] = model.state()[c];
      M.row(3 * N + c).setZero();
      M(3 * N + c, 3 * N + c) = 1.0;
      rhs[3 * N + c] = 0.0;
    }
    const Eigen::VectorXd fixed_point = M.partialPivLu().solve(rhs);
    // 1e-9 m: the stepping stops within ~1e-11 m of the fixed point; LU rounding is ~1e-14.
    EXPECT_LE((lifted - fixed_point).cwiseAbs().maxCoeff(), 1e-9);
  }
  // Left/right symmetric (exact in exact arithmetic; 1e-12 for rounding at O(0.1) m).
  EXPECT_NEAR(sag_plain_L, sag_plain_R, 1e-12);
  EXPECT_NEAR(sag_lifted_L, sag_lifted_R, 1e-12);
  for (const Eigen::VectorXd* s : {&plain, &lifted}) {
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) {
        const int k = 4 * r + c, mirror = 4 * r + (3 - c);
        EXPECT_NEAR((*s)[k], -(*s)[mirror], 1e-12) << "x of node " << k;
        EXPECT_NEAR((*s)[N + k], (*s)[N + mirror], 1e-12) << "y of node " << k;
        EXPECT_NEAR((*s)[2 * N + k], (*s)[2 * N + mirror], 1e-12) << "z of node " << k;
      }
    }
    // Gravity acts along z only: nothing moves in y, and at rest the velocities vanish
    // (1e-10 m/s: the stop criterion is 1e-13 m per step of 0.02 s).
    EXPECT_LE(s->segment(N, N).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LE(s->tail(3 * N).cwiseAbs().maxCoeff(), 1e-10);
  }
}

// ---------------------------------------------------------------------------------------------
// The local cloth frame (docs/method.md §1.6)
// ---------------------------------------------------------------------------------------------

TEST(LinearComFrames, YawRotationInvariance) {
  Physics physics;
  physics.ts_s = 0.02;
  const int N = 16;
  // A perturbed hanging cloth (seeded, local generator) with non-zero velocities.
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> d(-0.01, 0.01);
  Eigen::VectorXd x0 =
      mesh::FlatMesh({4, 4}, 0.3, 0.3, Eigen::Vector3d(0.4, -0.3, 0.5), 0.25);
  for (int i = 0; i < x0.size(); ++i) x0[i] += d(rng);
  const Eigen::Matrix3d Rz = Yaw(0.7);
  Eigen::VectorXd x0_rot = x0;
  mesh::RotateState(x0_rot, N, Rz);

  LinearClothModel plain({4, 4}, physics, LutN4Ts002(), {});
  LinearClothModel rotated({4, 4}, physics, LutN4Ts002(), {});
  plain.Reset(x0);
  rotated.Reset(x0_rot);
  for (int step = 0; step < 10; ++step) {
    mesh::CornerPair g = UpperCorners(plain);
    g.left_W += Eigen::Vector3d(0.004, -0.002, 0.003 * step);
    g.right_W += Eigen::Vector3d(-0.001, 0.005, -0.002);
    mesh::CornerPair g_rot;
    g_rot.left_W = Rz * g.left_W;
    g_rot.right_W = Rz * g.right_W;
    plain.Step(g, 0.02);
    rotated.Step(g_rot, 0.02);
  }
  Eigen::VectorXd expected = plain.state();
  mesh::RotateState(expected, N, Rz);
  // 1e-12: positions O(1) m, velocities O(1) m/s; ten steps of rounding stay far below.
  EXPECT_LE((rotated.state() - expected).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(LinearComFrames, GraspedCornersFollowTheGraspWithZeroVelocity) {
  Physics physics;
  physics.ts_s = 0.02;
  const int N = 16;
  LinearClothModel model({4, 4}, physics, LutN4Ts002(), {});
  model.Reset(mesh::FlatMesh({4, 4}, 0.3, 0.3, Eigen::Vector3d(0, -0.4, 0.5), 1.1));
  mesh::CornerPair g = UpperCorners(model);
  g.left_W += Eigen::Vector3d(0.01, 0.0, 0.005);
  g.right_W += Eigen::Vector3d(0.0, -0.01, 0.0);
  model.Step(g, 0.02 + 5e-7);  // within ts_tolerance_s = 1e-6
  const mesh::CornerPair now = UpperCorners(model);
  // p+ = p + u exactly in the local frame; rotating in and out costs ~1e-16 relative.
  EXPECT_LE((now.left_W - g.left_W).cwiseAbs().maxCoeff(), 1e-14);
  EXPECT_LE((now.right_W - g.right_W).cwiseAbs().maxCoeff(), 1e-14);
  for (int a = 0; a < 3; ++a) {
    EXPECT_LE(std::abs(model.state()[3 * N + a * N + 12]), 1e-15);
    EXPECT_LE(std::abs(model.state()[3 * N + a * N + 15]), 1e-15);
  }
  // dt must equal Ts within the tolerance: the model is discrete at Ts.
  EXPECT_EQ(ThrownMessage([&] { model.Step(g, 0.01); }),
            "model/linear_com: step dt_s = 0.01 s, but the model is discrete at Ts = 0.02 s "
            "(allowed |dt_s - Ts| <= 1e-06 s)");
}

// local_frame = false: no rotation at all (the authors' open-loop learning rollouts).
TEST(LinearComFrames, WorldFrameModeDoesNotRotate) {
  Physics physics;
  physics.ts_s = 0.02;
  const int N = 16;
  LinearClothModel::Options world;
  world.local_frame = false;
  LinearClothModel model({4, 4}, physics, LutN4Ts002(), world);
  const Eigen::VectorXd x0 =
      mesh::FlatMesh({4, 4}, 0.3, 0.3, Eigen::Vector3d(0.1, -0.4, 0.5), 0.9);
  model.Reset(x0);
  EXPECT_EQ(model.FrameOf(x0), Eigen::Matrix3d::Identity());
  mesh::CornerPair g = UpperCorners(model);
  g.left_W.x() += 0.01;
  Vector6d u = Vector6d::Zero();
  u[0] = 0.01;
  Eigen::VectorXd expected(6 * N);
  model.AdvanceLocal(x0, u, nullptr, expected);
  model.Step(g, 0.02);
  // The same arithmetic except u = g - p (one subtraction): 1e-15.
  EXPECT_LE((model.state() - expected).cwiseAbs().maxCoeff(), 1e-15);
}

// ---------------------------------------------------------------------------------------------
// External forces
// ---------------------------------------------------------------------------------------------

TEST(LinearComExternalForce, AddsTsOverMTimesForceForOneStepOnly) {
  Physics physics;
  physics.ts_s = 0.02;
  const int N = 16;
  const Eigen::VectorXd x0 =
      mesh::FlatMesh({4, 4}, 0.3, 0.3, Eigen::Vector3d(0, -0.4, 0.5), 0.6);
  LinearClothModel pushed({4, 4}, physics, LutN4Ts002(), {});
  LinearClothModel free({4, 4}, physics, LutN4Ts002(), {});
  pushed.Reset(x0);
  free.Reset(x0);
  Eigen::VectorXd F = Eigen::VectorXd::Zero(3 * N);
  F[5] = 0.3;            // node 5, world x [N]
  F[2 * N + 5] = -0.2;   // node 5, world z
  F[N + 15] = 1.0;       // node 15 is grasped: ignored
  pushed.SetExternalForce(F);
  const mesh::CornerPair hold = UpperCorners(free);
  pushed.Step(hold, 0.02);
  free.Step(hold, 0.02);
  const Eigen::VectorXd diff = pushed.state() - free.state();
  // Explicit Euler: the velocity of node 5 changes by (Ts/m) F = 0.2 F (in world frame after
  // rotating back); positions and every other node are untouched. 1e-14: rounding of O(1).
  Eigen::VectorXd expected = Eigen::VectorXd::Zero(6 * N);
  expected[3 * N + 5] = 0.2 * 0.3;
  expected[3 * N + 2 * N + 5] = 0.2 * -0.2;
  EXPECT_LE((diff - expected).cwiseAbs().maxCoeff(), 1e-14);

  // The force is held for one step only: `twice` sets it again before its second step, and
  // the model is affine in the force, so after two steps `twice` - `pushed` is exactly the
  // one-step contribution (Ts/m) F again; had `pushed` kept its force, the difference would be 0.
  LinearClothModel twice({4, 4}, physics, LutN4Ts002(), {});
  twice.Reset(x0);
  twice.SetExternalForce(F);
  twice.Step(hold, 0.02);
  twice.SetExternalForce(F);
  twice.Step(hold, 0.02);
  pushed.Step(hold, 0.02);
  EXPECT_LE((twice.state() - pushed.state() - expected).cwiseAbs().maxCoeff(), 1e-14);

  EXPECT_EQ(ThrownMessage([&] { pushed.SetExternalForce(Eigen::VectorXd::Zero(5)); }),
            "model/linear_com: set_external_force: 5 values, expected 48 (3 x 16 nodes)");
}

// ---------------------------------------------------------------------------------------------
// Parameters
// ---------------------------------------------------------------------------------------------

TEST(LinearComParams, SetParamsRebuildsAAndF) {
  Physics physics;
  physics.ts_s = 0.02;
  LinearClothModel model({4, 4}, physics, LutN4Ts002(), {});
  model.ResetFlat(0.3);
  EXPECT_EQ(ParamNames(), (std::vector<std::string>{"kx_n_per_m", "ky_n_per_m", "kz_n_per_m",
                                                    "bx_n_s_per_m", "by_n_s_per_m",
                                                    "bz_n_s_per_m", "delta_l0z_m"}));
  Params p;
  p.stiffness_n_per_m = {-200, -15, -200};
  p.damping_n_s_per_m = {-4, -2.5, -4};
  p.delta_l0z_m = 0.03;
  model.SetParams(p);
  EXPECT_EQ(ToVector(model.params()), (std::vector<double>{-200, -15, -200, -4, -2.5, -4, 0.03}));
  const int N = 16;
  // Node 5 has 4 neighbours: A[3N+5, 5] = (Ts/m) kx 4 = 0.2 * -200 * 4 = -160.
  EXPECT_NEAR(model.matrices().A(3 * N + 5, 5), -160.0, 1e-12);
  // Node 9 (row 2, below the top row): s_z = 0.03 from the shortened link to node 13, so
  // f_z = -(kz/m) 0.03 - g = 2000 * 0.03 - 9.8 = 50.2 (flat mesh spacing cancels).
  EXPECT_NEAR(model.matrices().f[3 * N + 2 * N + 9], 50.2, 1e-9);
  // The rebuild equals a model built with these parameters from the start.
  LinearClothModel fresh({4, 4}, physics, p, {});
  fresh.ResetFlat(0.3);
  EXPECT_EQ(model.matrices().A, fresh.matrices().A);
  EXPECT_EQ(model.matrices().f, fresh.matrices().f);

  // A positive k is rejected with its value, and the model keeps its parameters.
  Params bad = p;
  bad.stiffness_n_per_m.y() = 5.0;
  EXPECT_EQ(ThrownMessage([&] { model.SetParams(bad); }),
            "model/linear_com: stiffness_n_per_m[1] (ky_n_per_m) = 5; expected a finite number "
            "<= 0 (k multiplies the positive-semidefinite graph Laplacian, docs/method.md §1.4)");
  bad = p;
  bad.damping_n_s_per_m.z() = 0.5;
  EXPECT_THAT(ThrownMessage([&] { model.SetParams(bad); }),
              HasSubstr("damping_n_s_per_m[2] (bz_n_s_per_m) = 0.5; expected a finite number <= 0"));
  bad = p;
  bad.delta_l0z_m = -0.01;
  EXPECT_EQ(ThrownMessage([&] { model.SetParams(bad); }),
            "model/linear_com: delta_l0z_m = -0.01; expected a finite number >= 0");
  EXPECT_EQ(ToVector(model.params()), ToVector(p));
  EXPECT_THAT(ThrownMessage([] { FromVector({1, 2}); }),
              HasSubstr("parameter vector of 2 values, expected 7"));
}

TEST(LinearComParams, NothingWorksBeforeAReset) {
  Physics physics;
  physics.ts_s = 0.02;
  LinearClothModel model({4, 4}, physics, LutN4Ts002(), {});
  EXPECT_FALSE(model.is_reset());
  const std::string why =
      ": reset the model first (no rest shape: the host gave no cloth_width_m and reset was "
      "not called)";
  EXPECT_EQ(ThrownMessage([&] { model.matrices(); }), "model/linear_com: get_linear" + why);
  EXPECT_EQ(ThrownMessage([&] { model.Step({}, 0.02); }), "model/linear_com: step" + why);
  EXPECT_EQ(ThrownMessage([&] { model.state(); }), "model/linear_com: get_state" + why);
}

// ---------------------------------------------------------------------------------------------
// The LUT (docs/method.md §1.8)
// ---------------------------------------------------------------------------------------------

using LinearComLut = WithDataPack;

TEST_F(LinearComLut, ReadsEveryRowOfTheDataPack) {
  const std::vector<LutRow> rows = ReadParamsLut(LutPath());
  ASSERT_EQ(rows.size(), 8u);
  EXPECT_EQ(rows[2].n, 4);
  EXPECT_EQ(rows[2].ts_s, 0.02);
  // The same decimal text parses to the same double: exact.
  EXPECT_EQ(ToVector(rows[2].params), ToVector(LutN4Ts002()));
  EXPECT_EQ(rows[7].n, 7);
  EXPECT_EQ(rows[7].ts_s, 0.025);
}

TEST_F(LinearComLut, TsMatchesWithinToleranceNeverByEquality) {
  const std::vector<LutRow> rows = ReadParamsLut(LutPath());
  // 0.02 + 1e-9 is within 1e-6 of the CSV's 0.02: the n 4 row.
  EXPECT_EQ(ToVector(LookupParams(rows, LutPath(), 4, 0.02 + 1e-9, 1e-6)), ToVector(LutN4Ts002()));
  // 0.1 + 0.2 - 0.28 != 0.02 as doubles, yet it is 0.02 to the tolerance.
  EXPECT_EQ(ToVector(LookupParams(rows, LutPath(), 4, 0.1 + 0.2 - 0.28, 1e-6)),
            ToVector(LutN4Ts002()));
  // 1e-5 off is outside 1e-6.
  EXPECT_THAT(ThrownMessage([&] { LookupParams(rows, LutPath(), 4, 0.02001, 1e-6); }),
              HasSubstr("has no row for n = 4, Ts = 0.02001 s"));
}

TEST_F(LinearComLut, MissingRowListsTheRowsAndHowToGiveValues) {
  EXPECT_EQ(ThrownMessage([] { ResolveParams({}, {5, 5}, 0.02, 1e-6, LutPath()); }),
            "model/linear_com: parameter LUT \"" + LutPath().string() +
                "\" has no row for n = 5, Ts = 0.02 s (|dTs| <= 1e-06 s); rows (n, Ts) "
                "present: " +
                kLutRows + "; " + kExplicitHint + ", or use a listed (n, Ts)");
  // LUT rows exist only for square meshes.
  EXPECT_EQ(ThrownMessage([] { ResolveParams({}, {4, 5}, 0.02, 1e-6, LutPath()); }),
            "model/linear_com: parameter LUT \"" + LutPath().string() +
                "\" has rows only for square meshes, this mesh is 4x5 (n_rows x n_cols); " +
                kExplicitHint);
}

TEST(LinearComLutFile, MissingFileIsAnErrorNamingFileNAndTs) {
  const fs::path missing = "/nonexistent/ThetaMdl_LUT.csv";
  EXPECT_EQ(ThrownMessage([&] { ResolveParams({}, {4, 4}, 0.02, 1e-6, missing); }),
            "model/linear_com: parameter LUT \"/nonexistent/ThetaMdl_LUT.csv\" not found "
            "(needed for n = 4, Ts = 0.02 s because stiffness_n_per_m, damping_n_s_per_m and "
            "delta_l0z_m are not all given); set lut_file, or " +
                kExplicitHint);
  EXPECT_EQ(ThrownMessage([&] { ResolveParams({}, {4, 4}, 0.02, 1e-6, fs::path()); }),
            "model/linear_com: no parameter LUT (needed for n = 4, Ts = 0.02 s because "
            "stiffness_n_per_m, damping_n_s_per_m and delta_l0z_m are not all given): lut_file "
            "is empty and the host has no data pack (data_dir); set lut_file, or " +
                kExplicitHint);
}

TEST(LinearComLutFile, AllExplicitValuesNeedNoLut) {
  ExplicitParams given;
  given.stiffness_n_per_m = Eigen::Vector3d(-1, -2, -3);
  given.damping_n_s_per_m = Eigen::Vector3d(-0.1, -0.2, -0.3);
  given.delta_l0z_m = 0.01;
  // Neither the missing file nor the missing row (n 5, Ts 0.033) matters.
  const Params p = ResolveParams(given, {5, 5}, 0.033, 1e-6, "/nonexistent/lut.csv");
  EXPECT_EQ(ToVector(p), (std::vector<double>{-1, -2, -3, -0.1, -0.2, -0.3, 0.01}));
  given.stiffness_n_per_m = Eigen::Vector3d(-1, 2, -3);
  EXPECT_THAT(ThrownMessage([&] { ResolveParams(given, {5, 5}, 0.033, 1e-6, ""); }),
              HasSubstr("stiffness_n_per_m[1] (ky_n_per_m) = 2; expected a finite number <= 0"));
}

TEST_F(LinearComLut, PartialOverrideMixesWithTheLutRow) {
  ExplicitParams given;
  given.damping_n_s_per_m = Eigen::Vector3d(-9, -8, -7);
  const Params p = ResolveParams(given, {4, 4}, 0.02, 1e-6, LutPath());
  Params expected = LutN4Ts002();
  expected.damping_n_s_per_m = {-9, -8, -7};
  EXPECT_EQ(ToVector(p), ToVector(expected));
  ExplicitParams only_lift;
  only_lift.delta_l0z_m = 0.0;
  Params no_lift = LutN4Ts002();
  no_lift.delta_l0z_m = 0.0;
  EXPECT_EQ(ToVector(ResolveParams(only_lift, {4, 4}, 0.02, 1e-6, LutPath())), ToVector(no_lift));
}

TEST(LinearComLutFile, HeaderOfTheMatlabCopyIsAccepted) {
  const fs::path dir = fs::temp_directory_path() /
                       ("clothmpc_linear_com_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path file = dir / "lut.csv";
  {
    std::ofstream out(file);
    out << "MdlSz,Ts,Th_stiffness_x,Th_stiffness_y,Th_stiffness_z,Th_damping_x,Th_damping_y,"
           "Th_damping_z,Th_z_sum\n"
        << "4,0.01,-1,-2,-3,-0.1,-0.2,-0.3,0.02\n";
  }
  const std::vector<LutRow> rows = ReadParamsLut(file);
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(ToVector(rows[0].params), (std::vector<double>{-1, -2, -3, -0.1, -0.2, -0.3, 0.02}));
  {
    std::ofstream out(file);
    out << "4,0.01,-1,-2,-3\n";
  }
  EXPECT_THAT(ThrownMessage([&] { ReadParamsLut(file); }),
              HasSubstr(file.string() + ":1: 5 columns, expected 9"));
  fs::remove_all(dir);
}

// ---------------------------------------------------------------------------------------------
// The plug-in through its C vtable (dlopen, as the host loads it)
// ---------------------------------------------------------------------------------------------

class LinearComPlugin
    : public clothmpc::testing::PluginVtableTest<clothmpc_model_vtable, WithDataPack> {
 protected:
  void SetUp() override {
    WithDataPack::SetUp();
    if (HasFatalFailure()) return;
    OpenVtable(CLOTHMPC_LINEAR_COM_PLUGIN_PATH);
  }

  // One step of 20 ms with the grasp `g`, through the plug-in and on the core model `core`.
  void StepBoth(clothmpc_instance* self, LinearClothModel& core, const mesh::CornerPair& g) {
    const clothmpc_grasp grasp{sizeof(clothmpc_grasp),
                               {g.left_W.x(), g.left_W.y(), g.left_W.z()},
                               {g.right_W.x(), g.right_W.y(), g.right_W.z()}};
    ASSERT_EQ(vtable_->step(self, &grasp, 0.02, &error_), CLOTHMPC_OK) << error_text_;
    core.Step(g, 0.02);
  }

  // The plug-in's state is the core model's, to the bit.
  void ExpectStateOf(clothmpc_instance* self, const LinearClothModel& core) {
    const int n6 = static_cast<int>(core.state().size());
    std::vector<double> state(static_cast<size_t>(n6));
    ASSERT_EQ(vtable_->get_state(self, state.data(), n6, &error_), CLOTHMPC_OK) << error_text_;
    EXPECT_EQ(Eigen::Map<Eigen::VectorXd>(state.data(), n6), core.state());
  }

  nlohmann::json Context(double ts_s, double width_m) const {
    return {{"ts_s", ts_s},          {"seed", 1},
            {"role", "com"},         {"data_dir", DataPack().string()},
            {"config_dir", "/tmp"},  {"cloth_width_m", width_m}};
  }
};

// The descriptor and the schema's shape are the conformance suite's (tests/conformance).

TEST_F(LinearComPlugin, CreateResetStepGetLinearDestroy) {
  clothmpc_instance* self =
      Create({{"plugin", "model/linear_com"}, {"n_rows", 4}}, Context(0.02, 0.3));
  ASSERT_NE(self, nullptr) << error_text_;

  const clothmpc_model_info info = GetInfo<clothmpc_model_info>(self);
  EXPECT_EQ(info.n_rows, 4);
  EXPECT_EQ(info.n_cols, 4);
  EXPECT_EQ(info.is_linear, 1);
  EXPECT_EQ(info.num_params, 7);
  EXPECT_EQ(info.ts_s, 0.02);

  // Parameters: the LUT row n 4, Ts 0.02 (exact: the same decimal text).
  std::vector<double> params(7);
  ASSERT_EQ(vtable_->get_params(self, params.data(), 7, &error_), CLOTHMPC_OK) << error_text_;
  EXPECT_EQ(params, ToVector(LutN4Ts002()));
  EXPECT_STREQ(vtable_->param_name(self, 0), "kx_n_per_m");
  EXPECT_STREQ(vtable_->param_name(self, 6), "delta_l0z_m");
  EXPECT_EQ(vtable_->param_name(self, 7), nullptr);

  // The core model the plug-in should equal, bit for bit (same code, same inputs).
  Physics physics;
  physics.ts_s = 0.02;
  LinearClothModel core({4, 4}, physics, LutN4Ts002(), {});
  core.ResetFlat(0.3);

  const int N = 16;
  std::vector<double> A(96 * 96), B(96 * 6), f(96), C(6 * 96);
  clothmpc_linear_model lin{sizeof(clothmpc_linear_model), A.data(), B.data(), f.data(),
                            C.data(), 0.0};
  // Before any reset, the rest shape is the flat square of cloth_width_m.
  ASSERT_EQ(vtable_->get_linear(self, &lin, &error_), CLOTHMPC_OK) << error_text_;
  EXPECT_EQ(lin.ts_s, 0.02);
  EXPECT_EQ(Eigen::Map<Eigen::MatrixXd>(A.data(), 96, 96), core.matrices().A);  // column-major
  EXPECT_EQ(Eigen::Map<Eigen::MatrixXd>(B.data(), 96, 6), core.matrices().B);
  EXPECT_EQ(Eigen::Map<Eigen::VectorXd>(f.data(), 96), core.matrices().f);
  EXPECT_EQ(Eigen::Map<Eigen::MatrixXd>(C.data(), 6, 96), core.matrices().C);
  // One entry by position in the column-major buffer: A(3N + 5, 5) = (Ts/m) kx 4.
  EXPECT_NEAR(A[5 * 96 + 3 * N + 5], 0.2 * -41.7998405537012 * 4, 1e-12);

  // Reset to a yawed cloth, step twice with a moving grasp, compare with the core.
  const Eigen::VectorXd x0 = mesh::InitialStateFromLowerCorners(
      {4, 4}, Eigen::Vector3d(-0.1, -0.45, 0.2), Eigen::Vector3d(0.15, -0.35, 0.2));
  ASSERT_EQ(vtable_->reset(self, x0.data(), 96, &error_), CLOTHMPC_OK) << error_text_;
  core.Reset(x0);
  for (int step = 0; step < 2; ++step) {
    mesh::CornerPair g = UpperCorners(core);
    g.left_W += Eigen::Vector3d(0.005, 0.002, -0.001);
    g.right_W += Eigen::Vector3d(0.004, -0.003, 0.002);
    StepBoth(self, core, g);
  }
  ExpectStateOf(self, core);

  // set_params / set_external_force through the table.
  std::vector<double> stiffer = params;
  stiffer[2] = -120.0;
  ASSERT_EQ(vtable_->set_params(self, stiffer.data(), 7, &error_), CLOTHMPC_OK) << error_text_;
  ASSERT_EQ(vtable_->get_params(self, params.data(), 7, &error_), CLOTHMPC_OK);
  EXPECT_EQ(params[2], -120.0);
  std::vector<double> force(48, 0.0);
  EXPECT_EQ(vtable_->set_external_force(self, force.data(), 48, &error_), CLOTHMPC_OK);

  // Errors come back as a status and a message, never as a throw.
  clothmpc_grasp grasp{sizeof(clothmpc_grasp), {0, 0, 0}, {0.3, 0, 0}};
  EXPECT_EQ(vtable_->step(self, &grasp, 0.01, &error_), CLOTHMPC_ERROR);
  EXPECT_STREQ(error_text_,
               "model/linear_com: step dt_s = 0.01 s, but the model is discrete at Ts = 0.02 s "
               "(allowed |dt_s - Ts| <= 1e-06 s)");
  EXPECT_EQ(vtable_->reset(self, x0.data(), 95, &error_), CLOTHMPC_ERROR);
  EXPECT_STREQ(error_text_, "reset: buffer of 95 doubles, expected 96");
  stiffer[0] = 3.0;
  EXPECT_EQ(vtable_->set_params(self, stiffer.data(), 7, &error_), CLOTHMPC_ERROR);
  EXPECT_THAT(error_text_, HasSubstr("stiffness_n_per_m[0] (kx_n_per_m) = 3;"));
  vtable_->destroy(self);
}

TEST_F(LinearComPlugin, ConfigErrorsArePinned) {
  // A missing (n, Ts) row, through the default LUT path <data_dir>/model/ThetaMdl_LUT.csv.
  EXPECT_EQ(Create({{"plugin", "model/linear_com"}, {"n_rows", 5}}, Context(0.02, 0.3)),
            nullptr);
  EXPECT_STREQ(error_text_,
               ("model/linear_com: parameter LUT \"" + LutPath().string() +
                "\" has no row for n = 5, Ts = 0.02 s (|dTs| <= 1e-06 s); rows (n, Ts) "
                "present: " +
                kLutRows + "; " + kExplicitHint + ", or use a listed (n, Ts)")
                   .c_str());
  // lut_file relative to config_dir (/tmp here), missing.
  EXPECT_EQ(Create({{"lut_file", "no_such_lut.csv"}}, Context(0.02, 0.3)), nullptr);
  EXPECT_THAT(error_text_,
              HasSubstr("parameter LUT \"/tmp/no_such_lut.csv\" not found (needed for n = 4"));
  // Explicit values, n 5 and Ts 0.033: no LUT is read.
  clothmpc_instance* self = Create({{"n_rows", 5},
                                    {"stiffness_n_per_m", {-10, -10, -10}},
                                    {"damping_n_s_per_m", {-1, -1, -1}},
                                    {"delta_l0z_m", 0.0}},
                                   Context(0.033, 0.0));
  ASSERT_NE(self, nullptr) << error_text_;
  // No cloth_width_m and no reset yet: get_linear asks for a reset.
  std::vector<double> A(150 * 150), B(150 * 6), f(150), C(6 * 150);
  clothmpc_linear_model lin{sizeof(clothmpc_linear_model), A.data(), B.data(), f.data(),
                            C.data(), 0.0};
  EXPECT_EQ(vtable_->get_linear(self, &lin, &error_), CLOTHMPC_ERROR);
  EXPECT_STREQ(error_text_,
               "model/linear_com: get_linear: reset the model first (no rest shape: the host "
               "gave no cloth_width_m and reset was not called)");
  vtable_->destroy(self);

  EXPECT_EQ(Create({{"n_row", 4}}, Context(0.02, 0.3)), nullptr);
  EXPECT_STREQ(error_text_,
               "model/linear_com: /n_row is not a known key (did you mean \"n_rows\"?); known: damping_n_s_per_m, "
               "delta_l0z_m, gravity_m_per_s2, local_frame, lut_file, mass_kg, n_cols, n_rows, "
               "stiffness_n_per_m, ts_tolerance_s");
  EXPECT_EQ(Create({{"n_rows", 1}}, Context(0.02, 0.3)), nullptr);
  EXPECT_STREQ(error_text_, "model/linear_com: /n_rows = 1; expected an integer >= 2");
  EXPECT_EQ(Create({{"stiffness_n_per_m", {-1, 2, -3}}}, Context(0.02, 0.3)), nullptr);
  EXPECT_THAT(error_text_, HasSubstr("model/linear_com: /stiffness_n_per_m/1 = 2; expected a "
                                     "number <= 0"));
  EXPECT_EQ(Create({{"delta_l0z_m", -0.01}}, Context(0.02, 0.3)), nullptr);
  EXPECT_STREQ(error_text_, "model/linear_com: /delta_l0z_m = -0.01; expected a number >= 0");
  EXPECT_EQ(Create(nlohmann::json::object(), Context(0.0, 0.3)), nullptr);
  EXPECT_STREQ(error_text_,
               "model/linear_com: context ts_s = 0 s (the host's /controller/ts_s); expected a "
               "number > 0: the model is discrete at Ts");
}

TEST_F(LinearComPlugin, WorldFrameOptionAndNonSquareMesh) {
  // A 3 x 5 mesh with explicit parameters (the LUT has square rows only), world frame.
  clothmpc_instance* self = Create({{"n_rows", 3},
                                    {"n_cols", 5},
                                    {"local_frame", false},
                                    {"stiffness_n_per_m", {-40, -40, -90}},
                                    {"damping_n_s_per_m", {-1.5, -1.5, -2}},
                                    {"delta_l0z_m", 0.05}},
                                   Context(0.02, 0.3));
  ASSERT_NE(self, nullptr) << error_text_;
  const clothmpc_model_info info = GetInfo<clothmpc_model_info>(self);
  EXPECT_EQ(info.n_rows, 3);
  EXPECT_EQ(info.n_cols, 5);
  const Eigen::VectorXd x0 =
      mesh::FlatMesh({3, 5}, 0.3, 0.2, Eigen::Vector3d(0, -0.4, 0.4), 0.8);
  ASSERT_EQ(vtable_->reset(self, x0.data(), 90, &error_), CLOTHMPC_OK) << error_text_;
  Physics physics;
  physics.ts_s = 0.02;
  Params p;
  p.stiffness_n_per_m = {-40, -40, -90};
  p.damping_n_s_per_m = {-1.5, -1.5, -2};
  p.delta_l0z_m = 0.05;
  LinearClothModel::Options world;
  world.local_frame = false;
  LinearClothModel core({3, 5}, physics, p, world);
  core.Reset(x0);
  StepBoth(self, core, UpperCorners(core));
  ExpectStateOf(self, core);
  vtable_->destroy(self);
}

}  // namespace
}  // namespace clothmpc::linear_com
