// Tests of model/bullet_som: the node order, the kinematic grasp, stability over the paper's
// Ts range, the hanging rest shape, energy decay, external forces, the learnable parameters,
// the aerodynamic models and the plug-in through its C vtable.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <tuple>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "bullet_cloth.h"
#include "clothmpc/sdk/abi.h"
#include "clothmpc/sdk/plugin.h"
#include "clothmpc/testing/plugin_library.h"
#include "clothmpc/testing/thrown.h"

namespace clothmpc::bullet_som {
namespace {

using ::testing::HasSubstr;
using clothmpc::testing::ThrownMessage;

// ---------------------------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------------------------

constexpr double kWidth = 0.3;  // the paper's cloth side [m]

Options Square(int n) {
  Options o;
  o.grid = {n, n};
  return o;
}

Eigen::Vector3d Position(const Eigen::VectorXd& x, int num_nodes, int k) {
  return mesh::NodePosition(x, num_nodes, k);
}

mesh::CornerPair UpperCorners(const BulletCloth& cloth, const Eigen::VectorXd& x) {
  mesh::CornerPair c;
  c.left_W = Position(x, cloth.num_nodes(), cloth.grid().upper_left());
  c.right_W = Position(x, cloth.num_nodes(), cloth.grid().upper_right());
  return c;
}

// Kinetic + gravitational potential energy [J] of a state, with Bullet's node masses (the
// grasped corners are driven, so they are left out).
double Energy(const BulletCloth& cloth, const Eigen::VectorXd& x) {
  const int n = cloth.num_nodes();
  const double m = cloth.params().mass_kg / n;
  const double g = cloth.options().gravity_m_per_s2;
  double e = 0.0;
  for (int k = 0; k < n; ++k) {
    if (k == cloth.grid().upper_left() || k == cloth.grid().upper_right()) continue;
    e += m * (0.5 * mesh::NodeVelocity(x, n, k).squaredNorm() + g * x[2 * n + k]);
  }
  return e;
}

// Largest |length / rest length - 1| over the structural links.
double MaxStructuralStrain(const BulletCloth& cloth, const Eigen::VectorXd& x) {
  const int n = cloth.num_nodes();
  double worst = 0.0;
  for (const LinkInfo& l : cloth.Links()) {
    if (l.kind != LinkKind::kStructural) continue;
    const double length = (Position(x, n, l.node_a) - Position(x, n, l.node_b)).norm();
    worst = std::max(worst, std::abs(length / l.rest_length_m - 1.0));
  }
  return worst;
}

// The swinging grasp motion used by the stability and energy tests: both corners translate
// together, 0.1 m out of the cloth plane (y) at 0.8 Hz (near the cloth's pendulum frequency),
// 0.05 m along the corner line at 0.5 Hz and 0.05 m vertically at 1.1 Hz.
mesh::CornerPair Swing(const mesh::CornerPair& start, double t_s) {
  const double kTwoPi = 2.0 * M_PI;
  const Eigen::Vector3d d(0.05 * std::sin(kTwoPi * 0.5 * t_s), 0.1 * std::sin(kTwoPi * 0.8 * t_s),
                          0.05 * std::sin(kTwoPi * 1.1 * t_s));
  mesh::CornerPair g = start;
  g.left_W += d;
  g.right_W += d;
  return g;
}

void Hold(BulletCloth& cloth, const mesh::CornerPair& grasp, double ts_s, double seconds) {
  const int steps = static_cast<int>(std::lround(seconds / ts_s));
  for (int i = 0; i < steps; ++i) cloth.Step(grasp, ts_s);
}

// ---------------------------------------------------------------------------------------------
// Node order (docs/method.md §1.1-1.2): Bullet node k is canonical node k
// ---------------------------------------------------------------------------------------------

// A 4 x 5 mesh (non-square, so a row/column swap shows), every node moved off the flat grid
// by a seeded random offset and given a random velocity.
Eigen::VectorXd ScrambledState(const mesh::Grid& grid, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> offset(-0.01, 0.01), speed(-0.2, 0.2);
  Eigen::VectorXd x = mesh::FlatMesh(grid, kWidth, kWidth, Eigen::Vector3d(0.1, -0.4, 0.3), 0.4);
  const int n = grid.num_nodes();
  for (int i = 0; i < 3 * n; ++i) x[i] += offset(rng);
  for (int i = 3 * n; i < 6 * n; ++i) x[i] = speed(rng);
  return x;
}

TEST(BulletSomNodeOrder, ResetThenGetStateIsExact) {
  Options o;
  o.grid = {4, 5};
  BulletCloth cloth(o, Params{});
  EXPECT_FALSE(cloth.has_cloth());
  const Eigen::VectorXd x = ScrambledState(o.grid, 11);
  cloth.Reset(x);
  ASSERT_TRUE(cloth.has_cloth());
  // Bit for bit: Bullet holds doubles and the state is copied, not transformed.
  EXPECT_EQ(cloth.State(), x);
}

TEST(BulletSomNodeOrder, LinksJoinCanonicalNeighboursWithRestLengthsFromTheResetState) {
  Options o;
  o.grid = {4, 5};
  BulletCloth cloth(o, Params{});
  const Eigen::VectorXd x = ScrambledState(o.grid, 12);
  cloth.Reset(x);
  const int n = o.grid.num_nodes();
  int count[3] = {0, 0, 0};
  for (const LinkInfo& l : cloth.Links()) {
    const int dr = std::abs(l.node_a / 5 - l.node_b / 5);
    const int dc = std::abs(l.node_a % 5 - l.node_b % 5);
    switch (l.kind) {
      case LinkKind::kStructural:
        EXPECT_EQ(dr + dc, 1) << l.node_a << "-" << l.node_b;
        break;
      case LinkKind::kShear:
        EXPECT_TRUE(dr == 1 && dc == 1) << l.node_a << "-" << l.node_b;
        break;
      case LinkKind::kBending:
        EXPECT_TRUE((dr == 2 && dc == 0) || (dr == 0 && dc == 2)) << l.node_a << "-" << l.node_b;
        break;
    }
    ++count[static_cast<int>(l.kind)];
    // The rest length is the distance of canonical nodes a and b in the reset state: a
    // permuted Bullet node order would give a different pair. 1e-15 relative: the same
    // square root of the same sum, possibly in another order.
    const double d = (Position(x, n, l.node_a) - Position(x, n, l.node_b)).norm();
    EXPECT_NEAR(l.rest_length_m, d, 1e-15 * d);
  }
  EXPECT_EQ(count[0], 4 * 4 + 3 * 5);  // rows x (cols-1) + (rows-1) x cols
  EXPECT_EQ(count[1], 2 * 3 * 4);      // two diagonals per quad
  EXPECT_EQ(count[2], 4 * 3 + 2 * 5);  // rows x (cols-2) + (rows-2) x cols

  // Upper corners N - n_cols = 15 and N - 1 = 19 are kinematic; the rest carry M/N each.
  for (int k = 0; k < n; ++k) {
    if (k == 15 || k == 19) {
      EXPECT_EQ(cloth.InverseMass(k), 0.0) << k;
    } else {
      EXPECT_DOUBLE_EQ(cloth.InverseMass(k), n / Params{}.mass_kg) << k;
    }
  }
}

TEST(BulletSomNodeOrder, EveryNodeMovesWithItsOwnVelocity) {
  // The scrambled shape moving rigidly (v_k = v0 + w x (p_k - p_0), a different velocity for
  // every node, the grasp moving with it): after one short step every free node k has moved
  // by v_k dt, so node k of the physics is canonical node k.
  Options o;
  o.grid = {4, 5};
  BulletCloth cloth(o, Params{});
  Eigen::VectorXd x = ScrambledState(o.grid, 13);
  const int n = o.grid.num_nodes();
  const Eigen::Vector3d v0(0.1, -0.05, 0.08), w(1.5, -2.0, 2.5);  // [m/s], [rad/s]
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector3d v = v0 + w.cross(Position(x, n, k) - Position(x, n, 0));
    for (int a = 0; a < 3; ++a) x[3 * n + a * n + k] = v[a];
  }
  cloth.Reset(x);
  const double dt = 1e-4;
  mesh::CornerPair g = UpperCorners(cloth, x);
  g.left_W += mesh::NodeVelocity(x, n, 15) * dt;
  g.right_W += mesh::NodeVelocity(x, n, 19) * dt;
  cloth.Step(g, dt);
  const Eigen::VectorXd y = cloth.State();
  for (int k = 0; k < n; ++k) {
    if (k == 15 || k == 19) continue;
    const Eigen::Vector3d moved = Position(y, n, k) - Position(x, n, k);
    const Eigen::Vector3d expected = mesh::NodeVelocity(x, n, k) * dt;
    // 2e-7 m: gravity adds g dt^2 (S + 1)/(2 S) = 5e-8 m, the rotation stretches the links
    // by second-order terms |w|^2 l dt^2 ~ 1e-8 m; the velocities of neighbouring nodes
    // differ by ~0.1 m/s, so a swapped node would be off by ~1e-5 m.
    EXPECT_LE((moved - expected).norm(), 2e-7) << "node " << k;
  }
}

TEST(BulletSomNodeOrder, ThreeColumnsWithBendingLeaveOutTheCornerToCornerLink) {
  // With n_cols = 3 the two grasped corners are two apart along the top row; a link between
  // two kinematic nodes does nothing and would feed 0 * inf to Bullet's velocity solver.
  BulletCloth cloth(Square(3), Params{});
  cloth.ResetFlat(kWidth);
  int bending = 0;
  for (const LinkInfo& l : cloth.Links()) {
    EXPECT_FALSE((l.node_a == 6 && l.node_b == 8) || (l.node_a == 8 && l.node_b == 6));
    bending += l.kind == LinkKind::kBending ? 1 : 0;
  }
  EXPECT_EQ(bending, 3 + 3 - 1);
}

TEST(BulletSomNodeOrder, ResetFlatIsTheVerticalSquareAtTheOrigin) {
  BulletCloth cloth(Square(10), Params{});
  cloth.ResetFlat(kWidth);
  const Eigen::VectorXd expected =
      mesh::FlatMesh({10, 10}, kWidth, kWidth, Eigen::Vector3d::Zero(), 0.0);
  EXPECT_EQ(cloth.State(), expected);
  EXPECT_EQ(Position(expected, 100, 0), Eigen::Vector3d(-0.15, 0, -0.15));
  EXPECT_EQ(Position(expected, 100, 99), Eigen::Vector3d(0.15, 0, 0.15));
}

// ---------------------------------------------------------------------------------------------
// The kinematic grasp
// ---------------------------------------------------------------------------------------------

TEST(BulletSomGrasp, CornersEndEachStepExactlyAtTheGraspWithTheLineVelocity) {
  BulletCloth cloth(Square(10), Params{});
  cloth.ResetFlat(kWidth);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> move(-0.01, 0.01), dt(0.005, 0.03);
  const int n = cloth.num_nodes();
  for (int step = 0; step < 200; ++step) {
    const Eigen::VectorXd before = cloth.State();
    mesh::CornerPair g = UpperCorners(cloth, before);
    g.left_W += Eigen::Vector3d(move(rng), move(rng), move(rng));
    g.right_W += Eigen::Vector3d(move(rng), move(rng), move(rng));
    if (step == 100) g.left_W.y() += 0.1;  // one big jump
    const double h = dt(rng);
    cloth.Step(g, h);
    const Eigen::VectorXd x = cloth.State();
    // 1e-9 m asked; the last substep assigns the grasp itself, so this holds exactly.
    EXPECT_LE((Position(x, n, 90) - g.left_W).norm(), 1e-9) << "step " << step;
    EXPECT_LE((Position(x, n, 99) - g.right_W).norm(), 1e-9) << "step " << step;
    EXPECT_EQ(Position(x, n, 90), g.left_W);
    EXPECT_EQ(Position(x, n, 99), g.right_W);
    // The velocity of the straight-line motion, (grasp - start)/dt: 1e-9 m/s covers the
    // rounding of a difference of positions O(0.3 m) divided by dt >= 5 ms.
    const Eigen::Vector3d v_left = (g.left_W - Position(before, n, 90)) / h;
    const Eigen::Vector3d v_right = (g.right_W - Position(before, n, 99)) / h;
    EXPECT_LE((mesh::NodeVelocity(x, n, 90) - v_left).norm(), 1e-9) << "step " << step;
    EXPECT_LE((mesh::NodeVelocity(x, n, 99) - v_right).norm(), 1e-9) << "step " << step;
  }
  EXPECT_TRUE(cloth.State().allFinite());
}

TEST(BulletSomGrasp, AnyPositiveDtIsOneLinearMotion) {
  // dt from 1 us to 1 s, with 1 and with 7 substeps; a tiny dt (h below machine epsilon
  // would make Bullet's variable-step mode skip the step) still lands on the grasp.
  for (int substeps : {1, 7}) {
    Options o = Square(5);
    o.substeps = substeps;
    BulletCloth cloth(o, Params{});
    cloth.ResetFlat(kWidth);
    for (double dt : {1e-6, 1e-3, 0.02, 1.0, 1e-15}) {
      mesh::CornerPair g = UpperCorners(cloth, cloth.State());
      g.left_W.z() += 1e-3;
      g.right_W.x() -= 1e-3;
      cloth.Step(g, dt);
      const Eigen::VectorXd x = cloth.State();
      EXPECT_EQ(Position(x, 25, 20), g.left_W) << "dt " << dt;
      EXPECT_EQ(Position(x, 25, 24), g.right_W) << "dt " << dt;
      EXPECT_TRUE(x.allFinite()) << "dt " << dt;
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Stability over the paper's Ts range for n 10 and 13, default parameters
// ---------------------------------------------------------------------------------------------

class BulletSomStability : public ::testing::TestWithParam<std::tuple<int, double>> {};

TEST_P(BulletSomStability, SwingsTenSecondsWithoutBlowingUp) {
  const auto [n, ts] = GetParam();
  BulletCloth cloth(Square(n), Params{});
  cloth.ResetFlat(kWidth);
  const int nodes = cloth.num_nodes();
  const mesh::CornerPair start = UpperCorners(cloth, cloth.State());
  const int steps = static_cast<int>(std::lround(10.0 / ts));
  double worst_strain = 0.0, worst_speed = 0.0;
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = -lo;
  for (int i = 1; i <= steps; ++i) {
    cloth.Step(Swing(start, i * ts), ts);
    const Eigen::VectorXd x = cloth.State();
    ASSERT_TRUE(x.allFinite()) << "step " << i;
    for (int k = 0; k < nodes; ++k) {
      lo = lo.cwiseMin(Position(x, nodes, k));
      hi = hi.cwiseMax(Position(x, nodes, k));
      worst_speed = std::max(worst_speed, mesh::NodeVelocity(x, nodes, k).norm());
    }
    worst_strain = std::max(worst_strain, MaxStructuralStrain(cloth, x));
  }
  std::printf("n %d Ts %.3f: max strain %.4f, max speed %.3f m/s, box [%.3f %.3f %.3f]..[%.3f "
              "%.3f %.3f]\n",
              n, ts, worst_strain, worst_speed, lo.x(), lo.y(), lo.z(), hi.x(), hi.y(), hi.z());
  // Stretch bound 5%: measured <= 1.9% (n 13, Ts 25 ms, the hardest case for the position
  // solver: longest internal step, most links in series) for this near-resonant swing; a
  // cloth that blows up stretches by orders of magnitude.
  EXPECT_LT(worst_strain, 0.05);
  // The grasp moves in [-0.2, 0.2] x [-0.1, 0.1] x [0.1, 0.2]; a 0.3 m cloth stretched by at
  // most 5% reaches no farther than 0.3 sqrt(2) 1.05 = 0.45 m from a corner. The box is that,
  // rounded up.
  EXPECT_GT(lo.minCoeff(), -0.7);
  EXPECT_LT(hi.maxCoeff(), 0.7);
  EXPECT_LT(hi.z(), 0.2 + 0.3 * 1.05);
  // Measured <= 1.3 m/s (the grasp itself moves at up to 0.6 m/s).
  EXPECT_LT(worst_speed, 5.0);
}

INSTANTIATE_TEST_SUITE_P(PaperTsRange, BulletSomStability,
                         ::testing::Combine(::testing::Values(10, 13),
                                            ::testing::Values(0.010, 0.015, 0.020, 0.025)),
                         [](const ::testing::TestParamInfo<std::tuple<int, double>>& info) {
                           return "n" + std::to_string(std::get<0>(info.param)) + "_Ts" +
                                  std::to_string(static_cast<int>(
                                      std::lround(std::get<1>(info.param) * 1000))) +
                                  "ms";
                         });

TEST(BulletSomStability, HangingFromTheFlatSquareStaysNearlyInextensible) {
  // Defaults, n 10 and 13, Ts 20 ms, 3 s holding the corners where they are.
  for (int n : {10, 13}) {
    BulletCloth cloth(Square(n), Params{});
    cloth.ResetFlat(kWidth);
    const Eigen::VectorXd x0 = cloth.State();
    Hold(cloth, UpperCorners(cloth, x0), 0.02, 3.0);
    const Eigen::VectorXd x = cloth.State();
    const double strain = MaxStructuralStrain(cloth, x);
    const double sag = x0[2 * n * n] - x[2 * n * n];  // lower-left corner, z
    std::printf("n %d hanging: max strain %.5f, lower corner sag %.6f m\n", n, strain, sag);
    // Measured 0.18% (n 10) and 0.43% (n 13); the bound 1% is the "nearly inextensible"
    // claim of the defaults (the paper's SOM is inextensible, docs/method.md §3). The lower
    // corner sags 0.2 mm (n 10) and 0.4 mm (n 13); 5 mm would be a stretchy cloth.
    EXPECT_LT(strain, 0.01);
    EXPECT_LT(std::abs(sag), 0.005);
  }
}

// ---------------------------------------------------------------------------------------------
// The hanging rest shape is left/right symmetric
// ---------------------------------------------------------------------------------------------

TEST(BulletSomRestShape, ReleasedFromHorizontalItHangsLeftRightSymmetric) {
  // A 10 x 10 cloth held horizontally by its upper corners (the rest of it pointing along -y
  // at z = 0.15 m) is released: it falls, swings and comes to rest hanging. Nothing in the
  // set-up tells left from right, so the rest shape must be mirror symmetric about x = 0.
  const int n = 10, nodes = 100;
  Eigen::VectorXd x = mesh::FlatMesh({n, n}, kWidth, kWidth, Eigen::Vector3d::Zero(), 0.0);
  for (int r = 0; r < n; ++r) {
    for (int c = 0; c < n; ++c) {
      x[nodes + r * n + c] = -(n - 1 - r) * kWidth / (n - 1);
      x[2 * nodes + r * n + c] = 0.15;
    }
  }
  BulletCloth cloth(Square(n), Params{});
  cloth.Reset(x);
  Hold(cloth, UpperCorners(cloth, x), 0.02, 12.0);
  const Eigen::VectorXd y = cloth.State();
  double asym = 0.0, speed = 0.0;
  for (int r = 0; r < n; ++r) {
    for (int c = 0; c < n; ++c) {
      const int k = r * n + c, m = r * n + (n - 1 - c);  // m: the mirror node of k
      const Eigen::Vector3d p = Position(y, nodes, k), q = Position(y, nodes, m);
      asym = std::max({asym, std::abs(p.x() + q.x()), std::abs(p.y() - q.y()),
                       std::abs(p.z() - q.z())});
      speed = std::max(speed, mesh::NodeVelocity(y, nodes, k).norm());
    }
  }
  const double drop = 0.15 - y[2 * nodes];  // the lower-left corner fell from z = 0.15 m
  std::printf("released: asymmetry %.3e m, max speed %.2e m/s, drop %.4f m\n", asym, speed, drop);
  EXPECT_NEAR(drop, kWidth, 0.01);  // it hangs: 0.3 m below the corners (1 cm: stretch, sag)
  EXPECT_LT(speed, 5e-3);           // and is at rest (measured 5e-4 m/s)
  // 5e-4 m (0.17% of the width): exactly symmetric up to the order in which Bullet's
  // Gauss-Seidel link solver visits the links (left to right), which a 12 s fall and swing
  // accumulates; measured 1.5e-4 m.
  EXPECT_LT(asym, 5e-4);
}

// ---------------------------------------------------------------------------------------------
// Energy decays with damping and no input
// ---------------------------------------------------------------------------------------------

// Hangs 1 s, swings 2 s, eases the grasp back to the start in 1 s and holds it for 6 s.
// Returns the excess energy E - E_rest (E_rest: the hung cloth before the swing) at the start
// of the hold and after every 0.5 s of it.
std::vector<double> ExcessEnergyAfterSwing(const Params& params, double* kinetic_ratio) {
  const double ts = 0.02;
  BulletCloth cloth(Square(10), params);
  cloth.ResetFlat(kWidth);
  const mesh::CornerPair start = UpperCorners(cloth, cloth.State());
  Hold(cloth, start, ts, 1.0);
  const double e_rest = Energy(cloth, cloth.State());
  for (int i = 1; i <= 100; ++i) cloth.Step(Swing(start, i * ts), ts);
  const mesh::CornerPair last = UpperCorners(cloth, cloth.State());
  for (int i = 1; i <= 50; ++i) {
    const double s = 0.5 - 0.5 * std::cos(M_PI * i / 50.0);
    mesh::CornerPair g;
    g.left_W = last.left_W + s * (start.left_W - last.left_W);
    g.right_W = last.right_W + s * (start.right_W - last.right_W);
    cloth.Step(g, ts);
  }
  auto kinetic = [&](const Eigen::VectorXd& x) {
    Eigen::VectorXd at_rest = x;
    at_rest.tail(300).setZero();
    return Energy(cloth, x) - Energy(cloth, at_rest);
  };
  const double k0 = kinetic(cloth.State());
  std::vector<double> excess = {Energy(cloth, cloth.State()) - e_rest};
  for (int window = 0; window < 12; ++window) {
    Hold(cloth, start, ts, 0.5);
    excess.push_back(Energy(cloth, cloth.State()) - e_rest);
  }
  *kinetic_ratio = kinetic(cloth.State()) / k0;
  return excess;
}

TEST(BulletSomEnergy, DecaysAfterASwingWithNoInput) {
  double kinetic_ratio = 0.0;
  const std::vector<double> e = ExcessEnergyAfterSwing(Params{}, &kinetic_ratio);
  std::printf("excess energy [J] every 0.5 s:");
  for (double v : e) std::printf(" %.3e", v);
  std::printf("; kinetic end/start %.2e\n", kinetic_ratio);
  ASSERT_GT(e[0], 1e-4);  // the swing put energy in (measured 3.6e-4 J)
  // Non-increasing every 0.5 s, up to 1e-6 J (0.3% of the start): the rest shape after the
  // swing differs from the one before by the solver's residual stretch, so E - E_rest settles
  // at about -1e-6 J instead of 0.
  for (size_t i = 1; i < e.size(); ++i) EXPECT_LE(e[i], e[i - 1] + 1e-6) << "window " << i;
  // After 6 s less than 2% is left, and the motion has died out (kinetic energy < 0.1% of
  // its value at the start of the hold).
  EXPECT_LT(e.back(), 0.02 * e[0]);
  EXPECT_LT(kinetic_ratio, 1e-3);
}

TEST(BulletSomEnergy, DampingAndDragAreWhatRemoveIt) {
  // The same run in vacuum without damping keeps far more energy: what the default removes is
  // Bullet's damping and drag, not (only) the position solver.
  Params undamped;
  undamped.damping_per_s = 0.0;
  undamped.drag_coefficient = 0.0;
  double ratio_default = 0.0, ratio_undamped = 0.0;
  const std::vector<double> e_default = ExcessEnergyAfterSwing(Params{}, &ratio_default);
  const std::vector<double> e_undamped = ExcessEnergyAfterSwing(undamped, &ratio_undamped);
  const double left_default = e_default.back() / e_default[0];
  const double left_undamped = e_undamped.back() / e_undamped[0];
  std::printf("energy left after 6 s: default %.4f, undamped %.4f\n", left_default,
              left_undamped);
  EXPECT_GT(left_undamped, 0.1);  // measured 0.37 (default: ~0)
  EXPECT_GT(left_undamped, 10.0 * std::max(left_default, 1e-3));
}

TEST(BulletSomEnergy, DampingRateMapsToBulletKdp) {
  Params p;
  p.damping_per_s = 0.7;
  Options o = Square(4);
  o.substeps = 8;
  BulletCloth cloth(o, p);
  // kDP = 1 - exp(-gamma dt / substeps); 1e-16: one rounding of expm1.
  EXPECT_NEAR(cloth.BulletDampingFor(0.02), 1.0 - std::exp(-0.7 * 0.02 / 8), 1e-16);
  EXPECT_NEAR(cloth.BulletDampingFor(0.01), 1.0 - std::exp(-0.7 * 0.01 / 8), 1e-16);
}

// ---------------------------------------------------------------------------------------------
// External forces
// ---------------------------------------------------------------------------------------------

// Two identical hung 10 x 10 cloths; `forced` gets the per-node force f on every free node.
struct Twins {
  BulletCloth forced{Square(10), Params{}};
  BulletCloth plain{Square(10), Params{}};
  mesh::CornerPair grasp;

  Twins() {
    forced.ResetFlat(kWidth);
    plain.ResetFlat(kWidth);
    grasp = UpperCorners(plain, plain.State());
    Hold(forced, grasp, 0.02, 1.0);
    Hold(plain, grasp, 0.02, 1.0);
  }

  void Step(const Eigen::VectorXd* force) {
    if (force != nullptr) forced.SetExternalForce(*force);
    forced.Step(grasp, 0.02);
    plain.Step(grasp, 0.02);
  }

  // Mean over the free nodes of (forced - plain), positions (velocity = false) or velocities.
  Eigen::Vector3d MeanDifference(bool velocity) const {
    const Eigen::VectorXd a = forced.State(), b = plain.State();
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (int k = 0; k < 100; ++k) {
      if (k == 90 || k == 99) continue;
      sum += velocity ? Eigen::Vector3d(mesh::NodeVelocity(a, 100, k) - mesh::NodeVelocity(b, 100, k))
                      : Eigen::Vector3d(Position(a, 100, k) - Position(b, 100, k));
    }
    return sum / 98.0;
  }
};

Eigen::VectorXd UniformForce(const Eigen::Vector3d& f_per_node) {
  Eigen::VectorXd force = Eigen::VectorXd::Zero(300);
  for (int k = 0; k < 100; ++k) {
    for (int a = 0; a < 3; ++a) force[a * 100 + k] = f_per_node[a];
  }
  return force;
}

TEST(BulletSomExternalForce, MovesTheClothInItsDirectionForOneStepOnly) {
  // A force of m a per node with a = 1 m/s^2, out of the plane (+y, -y) and along the corner
  // line (+x); in each case the cloth moves that way.
  const double m = Params{}.mass_kg / 100;
  for (const Eigen::Vector3d& dir : {Eigen::Vector3d(0, 1, 0), Eigen::Vector3d(0, -1, 0),
                                    Eigen::Vector3d(1, 0, 0)}) {
    Twins t;
    const Eigen::VectorXd force = UniformForce(m * 1.0 * dir);
    t.Step(&force);
    const Eigen::Vector3d d1 = t.MeanDifference(false);
    const Eigen::Vector3d v1 = t.MeanDifference(true);
    // Free motion in 20 substeps of symplectic Euler: a dt^2 (S + 1) / (2 S) = 2.1e-4 m.
    const double free = 1.0 * 0.02 * 0.02 * 21.0 / 40.0;
    std::printf("force along (%g %g %g): mean displacement (%.3e %.3e %.3e), free %.3e\n",
                dir.x(), dir.y(), dir.z(), d1.x(), d1.y(), d1.z(), free);
    // Along the force, and not more than free motion: out of the plane the cloth moves
    // almost freely (measured 0.99 free), along the corner line the links to the two fixed
    // corners hold it (measured 0.32 free).
    EXPECT_GT(d1.dot(dir), 0.2 * free);
    EXPECT_LT(d1.dot(dir), 1.01 * free);
    // Direction: the component across the force is < 10% of the one along it.
    EXPECT_LT((d1 - d1.dot(dir) * dir).norm(), 0.1 * d1.dot(dir));
    // The next step without a new force: no further push, the velocity gained does not grow
    // (1% for the drag and the damping, which only take away).
    t.Step(nullptr);
    const Eigen::Vector3d v2 = t.MeanDifference(true);
    EXPECT_GT(v1.dot(dir), 0.0);
    EXPECT_LE(v2.dot(dir), 1.01 * v1.dot(dir));
  }
}

TEST(BulletSomExternalForce, ForcesOnTheGraspedCornersDoNothing) {
  Twins t;
  Eigen::VectorXd force = Eigen::VectorXd::Zero(300);
  for (int k : {90, 99}) {
    for (int a = 0; a < 3; ++a) force[a * 100 + k] = 10.0;
  }
  t.Step(&force);
  EXPECT_EQ(t.forced.State(), t.plain.State());
}

TEST(BulletSomExternalForce, RejectsWrongSizesAndNonFiniteValues) {
  BulletCloth cloth(Square(4), Params{});
  EXPECT_EQ(ThrownMessage([&] { cloth.SetExternalForce(Eigen::VectorXd::Zero(47)); }),
            "model/bullet_som: set_external_force: 47 values, expected 3N = 48");
  Eigen::VectorXd f = Eigen::VectorXd::Zero(48);
  f[3] = NAN;
  EXPECT_EQ(ThrownMessage([&] { cloth.SetExternalForce(f); }),
            "model/bullet_som: set_external_force: force[3] = nan N; expected a finite number");
}

// ---------------------------------------------------------------------------------------------
// Learnable parameters
// ---------------------------------------------------------------------------------------------

TEST(BulletSomParams, NamesAndVectorRoundTrip) {
  EXPECT_EQ(ParamNames(),
            (std::vector<std::string>{"damping_per_s", "drag_coefficient", "lift_coefficient",
                                      "structural_stiffness", "shear_stiffness",
                                      "bending_stiffness", "mass_kg"}));
  Params p;
  p.damping_per_s = 0.3;
  p.drag_coefficient = 0.9;
  p.lift_coefficient = 0.1;
  p.structural_stiffness = 0.8;
  p.shear_stiffness = 0.4;
  p.bending_stiffness = 0.03;
  p.mass_kg = 0.05;
  EXPECT_EQ(ToVector(FromVector(ToVector(p))), ToVector(p));
  EXPECT_EQ(ToVector(p), (std::vector<double>{0.3, 0.9, 0.1, 0.8, 0.4, 0.03, 0.05}));
  EXPECT_EQ(ThrownMessage([] { FromVector({1, 2}); }),
            "model/bullet_som: parameter vector of 2 values, expected 7 (damping_per_s, "
            "drag_coefficient, lift_coefficient, structural_stiffness, shear_stiffness, "
            "bending_stiffness, mass_kg)");
}

TEST(BulletSomParams, SetParamsKeepsStateAndRestLengthsAndActsFromTheNextStep) {
  // Two cloths swung the same way for 1 s: deformed, moving.
  BulletCloth a(Square(10), Params{}), b(Square(10), Params{});
  a.ResetFlat(kWidth);
  b.ResetFlat(kWidth);
  const mesh::CornerPair start = UpperCorners(a, a.State());
  for (int i = 1; i <= 50; ++i) {
    a.Step(Swing(start, i * 0.02), 0.02);
    b.Step(Swing(start, i * 0.02), 0.02);
  }
  const Eigen::VectorXd before = a.State();
  std::vector<double> rest_before;
  for (const LinkInfo& l : a.Links()) rest_before.push_back(l.rest_length_m);

  // Same values again: nothing may change (Bullet's updateConstants() would have re-taken
  // every rest length from the deformed shape).
  a.SetParams(Params{});
  EXPECT_EQ(a.State(), before);
  for (int i = 51; i <= 60; ++i) {
    a.Step(Swing(start, i * 0.02), 0.02);
    b.Step(Swing(start, i * 0.02), 0.02);
  }
  EXPECT_EQ(a.State(), b.State());  // bit for bit

  // New values: the state stays, the rest lengths stay, the next step differs.
  Params changed;
  changed.structural_stiffness = 0.5;
  changed.bending_stiffness = 0.2;
  changed.drag_coefficient = 0.3;
  changed.damping_per_s = 1.0;
  changed.mass_kg = 0.05;
  const Eigen::VectorXd now = a.State();
  a.SetParams(changed);
  EXPECT_EQ(a.State(), now);
  std::vector<double> rest_after;
  for (const LinkInfo& l : a.Links()) rest_after.push_back(l.rest_length_m);
  // Nodes were not rebuilt: the rest lengths are still those of the flat square.
  EXPECT_EQ(rest_after.size(), rest_before.size());
  for (size_t i = 0; i < rest_before.size(); ++i) EXPECT_EQ(rest_after[i], rest_before[i]) << i;
  EXPECT_EQ(ToVector(a.params()), ToVector(changed));
  EXPECT_DOUBLE_EQ(a.InverseMass(0), 100 / 0.05);
  EXPECT_EQ(a.InverseMass(90), 0.0);
  a.Step(Swing(start, 61 * 0.02), 0.02);
  b.Step(Swing(start, 61 * 0.02), 0.02);
  EXPECT_GT((a.State() - b.State()).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(BulletSomParams, OutOfRangeValuesAreRejectedWithPinnedMessages) {
  BulletCloth cloth(Square(4), Params{});
  Params p;
  p.mass_kg = -1;
  EXPECT_EQ(ThrownMessage([&] { cloth.SetParams(p); }),
            "model/bullet_som: parameter mass_kg = -1; expected a number > 0");
  p = Params{};
  p.structural_stiffness = 1.5;
  EXPECT_EQ(ThrownMessage([&] { cloth.SetParams(p); }),
            "model/bullet_som: parameter structural_stiffness = 1.5; expected a number in (0, 1]");
  p = Params{};
  p.bending_stiffness = 0.0;
  EXPECT_EQ(ThrownMessage([&] { cloth.SetParams(p); }),
            "model/bullet_som: parameter bending_stiffness = 0; expected a number in (0, 1]");
  p = Params{};
  p.damping_per_s = NAN;
  EXPECT_EQ(ThrownMessage([&] { cloth.SetParams(p); }),
            "model/bullet_som: parameter damping_per_s = nan; expected a number >= 0");
  EXPECT_EQ(ToVector(cloth.params()), ToVector(Params{}));  // a rejected set changes nothing
}

// ---------------------------------------------------------------------------------------------
// Aerodynamic models
// ---------------------------------------------------------------------------------------------

TEST(BulletSomAero, EveryModelIsStableAndAirSlowsTheSwing) {
  // 3 s of the swing, n 10, Ts 20 ms; the largest node speed with each model against vacuum.
  auto run = [](AeroModel model, double air) {
    Options o = Square(10);
    o.aero_model = model;
    o.air_density_kg_per_m3 = air;
    BulletCloth cloth(o, Params{});
    cloth.ResetFlat(kWidth);
    const mesh::CornerPair start = UpperCorners(cloth, cloth.State());
    double speed = 0.0, strain = 0.0;
    for (int i = 1; i <= 150; ++i) {
      cloth.Step(Swing(start, i * 0.02), 0.02);
      const Eigen::VectorXd x = cloth.State();
      EXPECT_TRUE(x.allFinite());
      speed = std::max(speed, x.tail(300).cwiseAbs().maxCoeff());
      strain = std::max(strain, MaxStructuralStrain(cloth, x));
    }
    EXPECT_LT(strain, 0.05);
    return speed;
  };
  const double vacuum = run(AeroModel::kFTwoSidedLiftDrag, 0.0);
  for (int m = 0; m < static_cast<int>(AeroModelNames().size()); ++m) {
    const double speed = run(static_cast<AeroModel>(m), 1.2);
    std::printf("%-20s max speed %.3f m/s (vacuum %.3f)\n", AeroModelNames()[m].c_str(), speed,
                vacuum);
    // Every model only takes energy out (1e-9 m/s for identical runs of the one-sided ones).
    EXPECT_LE(speed, vacuum + 1e-9) << AeroModelNames()[m];
  }
  // The default model with C_d 1.2 in air visibly slows the swing (measured 0.55 of vacuum).
  EXPECT_LT(run(AeroModel::kFTwoSidedLiftDrag, 1.2), 0.8 * vacuum);
}

// ---------------------------------------------------------------------------------------------
// Options and input checks
// ---------------------------------------------------------------------------------------------

TEST(BulletSomChecks, BadOptionsAndInputsArePinned) {
  Options o = Square(2);
  EXPECT_EQ(ThrownMessage([&] { BulletCloth c(o, Params{}); }),
            "model/bullet_som: n_rows = 2; expected an integer in [3, 1000]");
  o = Square(4);
  o.substeps = 0;
  EXPECT_EQ(ThrownMessage([&] { BulletCloth c(o, Params{}); }),
            "model/bullet_som: substeps = 0; expected an integer in [1, 100000]");
  o = Square(4);
  o.air_density_kg_per_m3 = -1;
  EXPECT_EQ(ThrownMessage([&] { BulletCloth c(o, Params{}); }),
            "model/bullet_som: air_density_kg_per_m3 = -1; expected a number >= 0");

  BulletCloth cloth(Square(4), Params{});
  EXPECT_EQ(ThrownMessage([&] { cloth.State(); }),
            "model/bullet_som: get_state: reset the model first (no cloth yet)");
  EXPECT_EQ(ThrownMessage([&] { cloth.Step({}, 0.02); }),
            "model/bullet_som: step: reset the model first (no cloth yet)");
  EXPECT_EQ(ThrownMessage([&] { cloth.Reset(Eigen::VectorXd::Zero(95)); }),
            "model/bullet_som: reset: state of 95 values, expected 6N = 96 for a 4x4 mesh");
  Eigen::VectorXd x = mesh::FlatMesh({4, 4}, kWidth, kWidth, Eigen::Vector3d::Zero(), 0.0);
  x[5] = NAN;
  EXPECT_EQ(ThrownMessage([&] { cloth.Reset(x); }),
            "model/bullet_som: reset: state[5] = nan; expected a finite number");
  x = mesh::FlatMesh({4, 4}, kWidth, kWidth, Eigen::Vector3d::Zero(), 0.0);
  x[1] = x[0];  // node 1 onto node 0 (x; y and z already equal in row 0)
  EXPECT_EQ(ThrownMessage([&] { cloth.Reset(x); }),
            "model/bullet_som: reset: nodes 0 and 1 are linked but 0 m apart; expected linked "
            "nodes > 1e-9 m apart");
  EXPECT_FALSE(cloth.has_cloth());  // a rejected reset builds nothing
  cloth.ResetFlat(kWidth);
  mesh::CornerPair g = UpperCorners(cloth, cloth.State());
  EXPECT_EQ(ThrownMessage([&] { cloth.Step(g, 0.0); }),
            "model/bullet_som: step dt_s = 0 s; expected a finite number > 0");
  EXPECT_EQ(ThrownMessage([&] { cloth.Step(g, -0.01); }),
            "model/bullet_som: step dt_s = -0.01 s; expected a finite number > 0");
  g.right_W.y() = INFINITY;
  EXPECT_EQ(ThrownMessage([&] { cloth.Step(g, 0.02); }),
            "model/bullet_som: step: the grasp is not finite: left (-0.15, 0, 0.15), right "
            "(0.15, inf, 0.15)");
  EXPECT_EQ(ThrownMessage([&] { cloth.ResetFlat(0.0); }),
            "model/bullet_som: cloth width = 0 m; expected a finite number > 0");
}

TEST(BulletSomChecks, NonSquareMeshHangsWithItsOwnCorners) {
  Options o;
  o.grid = {5, 8};  // N = 40, grasped corners 32 and 39
  BulletCloth cloth(o, Params{});
  cloth.ResetFlat(kWidth);
  EXPECT_EQ(cloth.InverseMass(32), 0.0);
  EXPECT_EQ(cloth.InverseMass(39), 0.0);
  EXPECT_GT(cloth.InverseMass(7), 0.0);
  const mesh::CornerPair start = UpperCorners(cloth, cloth.State());
  for (int i = 1; i <= 100; ++i) cloth.Step(Swing(start, i * 0.02), 0.02);
  const Eigen::VectorXd x = cloth.State();
  EXPECT_TRUE(x.allFinite());
  EXPECT_EQ(Position(x, 40, 32), Swing(start, 2.0).left_W);
  EXPECT_EQ(Position(x, 40, 39), Swing(start, 2.0).right_W);
  EXPECT_LT(MaxStructuralStrain(cloth, x), 0.05);
}

// ---------------------------------------------------------------------------------------------
// The plug-in through its C vtable (dlopen, as the host loads it)
// ---------------------------------------------------------------------------------------------

class BulletSomPlugin : public clothmpc::testing::PluginVtableTest<clothmpc_model_vtable> {
 protected:
  void SetUp() override { OpenVtable(CLOTHMPC_BULLET_SOM_PLUGIN_PATH); }

  static nlohmann::json Context(double ts_s, double width_m) {
    return {{"ts_s", ts_s}, {"seed", 1}, {"role", "som"}, {"cloth_width_m", width_m}};
  }

  // The message of a create that must fail.
  std::string CreateError(const nlohmann::json& config) {
    clothmpc_instance* self = Create(config, Context(0.02, kWidth));
    if (self != nullptr) {
      vtable_->destroy(self);
      ADD_FAILURE() << "create succeeded for " << config.dump();
      return "";
    }
    return error_text_;
  }
};

TEST_F(BulletSomPlugin, CreateResetStepGetStateDestroy) {
  clothmpc_instance* self =
      Create({{"plugin", "model/bullet_som"}, {"n_rows", 10}}, Context(0.02, kWidth));
  ASSERT_NE(self, nullptr) << error_text_;

  const clothmpc_model_info info = GetInfo<clothmpc_model_info>(self);
  EXPECT_EQ(info.n_rows, 10);
  EXPECT_EQ(info.n_cols, 10);
  EXPECT_EQ(info.is_linear, 0);
  EXPECT_EQ(info.num_params, kNumParams);
  EXPECT_EQ(info.ts_s, 0.02);

  // Before any reset: the flat square of cloth_width_m at the origin.
  std::vector<double> state(600);
  ASSERT_EQ(vtable_->get_state(self, state.data(), 600, &error_), CLOTHMPC_OK) << error_text_;
  EXPECT_EQ(Eigen::Map<Eigen::VectorXd>(state.data(), 600),
            mesh::FlatMesh({10, 10}, kWidth, kWidth, Eigen::Vector3d::Zero(), 0.0));

  // Reset to the closed-loop start on a yawed reference, step with a moving grasp, and
  // compare with the core library stepped the same way (bit for bit: same code, same input).
  const Eigen::VectorXd x0 = mesh::InitialStateFromLowerCorners(
      {10, 10}, Eigen::Vector3d(-0.1, -0.45, 0.2), Eigen::Vector3d(0.15, -0.35, 0.2));
  ASSERT_EQ(vtable_->reset(self, x0.data(), 600, &error_), CLOTHMPC_OK) << error_text_;
  BulletCloth core(Square(10), Params{});
  core.Reset(x0);
  for (int step = 0; step < 5; ++step) {
    mesh::CornerPair g = UpperCorners(core, core.State());
    g.left_W += Eigen::Vector3d(0.004, 0.002, -0.001);
    g.right_W += Eigen::Vector3d(0.003, -0.002, 0.002);
    const clothmpc_grasp grasp{sizeof(clothmpc_grasp),
                               {g.left_W.x(), g.left_W.y(), g.left_W.z()},
                               {g.right_W.x(), g.right_W.y(), g.right_W.z()}};
    ASSERT_EQ(vtable_->step(self, &grasp, 0.02, &error_), CLOTHMPC_OK) << error_text_;
    core.Step(g, 0.02);
    ASSERT_EQ(vtable_->get_state(self, state.data(), 600, &error_), CLOTHMPC_OK);
    EXPECT_EQ(Position(Eigen::Map<Eigen::VectorXd>(state.data(), 600), 100, 90), g.left_W);
  }
  EXPECT_EQ(Eigen::Map<Eigen::VectorXd>(state.data(), 600), core.State());

  // Parameters through the table.
  EXPECT_STREQ(vtable_->param_name(self, 0), "damping_per_s");
  EXPECT_STREQ(vtable_->param_name(self, 6), "mass_kg");
  EXPECT_EQ(vtable_->param_name(self, 7), nullptr);
  std::vector<double> params(kNumParams);
  ASSERT_EQ(vtable_->get_params(self, params.data(), kNumParams, &error_), CLOTHMPC_OK);
  EXPECT_EQ(params, ToVector(Params{}));
  params[6] = 0.03;
  ASSERT_EQ(vtable_->set_params(self, params.data(), kNumParams, &error_), CLOTHMPC_OK)
      << error_text_;
  std::vector<double> back(kNumParams);
  ASSERT_EQ(vtable_->get_params(self, back.data(), kNumParams, &error_), CLOTHMPC_OK);
  EXPECT_EQ(back, params);
  std::vector<double> force(300, 0.0);
  EXPECT_EQ(vtable_->set_external_force(self, force.data(), 300, &error_), CLOTHMPC_OK);

  // Errors come back as a status and a message, never as a throw.
  params[6] = -1.0;
  EXPECT_EQ(vtable_->set_params(self, params.data(), kNumParams, &error_), CLOTHMPC_ERROR);
  EXPECT_STREQ(error_text_, "model/bullet_som: parameter mass_kg = -1; expected a number > 0");
  EXPECT_EQ(vtable_->set_params(self, params.data(), 6, &error_), CLOTHMPC_ERROR);
  EXPECT_STREQ(error_text_, "set_params: buffer of 6 doubles, expected 7");
  const clothmpc_grasp grasp{sizeof(clothmpc_grasp), {0, 0, 0}, {0.3, 0, 0}};
  EXPECT_EQ(vtable_->step(self, &grasp, 0.0, &error_), CLOTHMPC_ERROR);
  EXPECT_STREQ(error_text_, "step: dt_s = 0 s; expected a finite number > 0");  // the SDK adapter's check
  EXPECT_EQ(vtable_->reset(self, x0.data(), 599, &error_), CLOTHMPC_ERROR);
  EXPECT_STREQ(error_text_, "reset: buffer of 599 doubles, expected 600");
  clothmpc_linear_model lin{};
  lin.struct_size = sizeof(lin);
  EXPECT_EQ(vtable_->get_linear(self, &lin, &error_), CLOTHMPC_ERROR);
  EXPECT_STREQ(error_text_, "this model is not linear");
  vtable_->destroy(self);
}

TEST_F(BulletSomPlugin, WithoutAWidthTheModelWaitsForAReset) {
  clothmpc_instance* self = Create({{"n_rows", 13}, {"substeps", 10}}, Context(0.0, 0.0));
  ASSERT_NE(self, nullptr) << error_text_;
  std::vector<double> state(6 * 169);
  EXPECT_EQ(vtable_->get_state(self, state.data(), 6 * 169, &error_), CLOTHMPC_ERROR);
  EXPECT_STREQ(error_text_, "model/bullet_som: get_state: reset the model first (no cloth yet)");
  vtable_->destroy(self);
}

TEST_F(BulletSomPlugin, ConfigErrorsArePinned) {
  // Each entry and its message after the plug-in's name.
  const struct {
    nlohmann::json entry;
    std::string message;
  } cases[] = {
      {{{"n_row", 10}},
       "/n_row is not a known key (did you mean \"n_rows\"?); known: aero_model, "
       "air_density_kg_per_m3, bending_links, bending_stiffness, damping_per_s, "
       "drag_coefficient, drift_iterations, gravity_m_per_s2, lift_coefficient, mass_distribution, mass_kg, "
       "n_cols, n_rows, position_iterations, shear_links, shear_stiffness, "
       "structural_stiffness, substeps, velocity_iterations"},
      {{{"n_rows", 2}}, "/n_rows = 2; expected an integer in [3, 1000]"},
      {{{"mass_distribution", "lumped"}}, "/mass_distribution = \"lumped\"; expected one of \"uniform\", \"area\""},
      {{{"n_rows", 10.5}}, "/n_rows = 10.5; expected an integer in [3, 1000]"},
      {{{"n_cols", 2}}, "/n_cols = 2; expected 0 (= n_rows) or an integer in [3, 1000]"},
      {{{"substeps", 0}}, "/substeps = 0; expected an integer in [1, 100000]"},
      {{{"aero_model", "V_Pont"}},
       "/aero_model = \"V_Pont\"; expected one of \"V_Point\", "
       "\"V_TwoSided\", \"V_TwoSidedLiftDrag\", \"V_OneSided\", \"F_TwoSided\", "
       "\"F_TwoSidedLiftDrag\", \"F_OneSided\""},
      {{{"structural_stiffness", 1.5}}, "/structural_stiffness = 1.5; expected a number in (0, 1]"},
      {{{"shear_stiffness", 0}}, "/shear_stiffness = 0; expected a number in (0, 1]"},
      {{{"damping_per_s", -0.1}}, "/damping_per_s = -0.1; expected a number >= 0"},
      {{{"mass_kg", 0}}, "/mass_kg = 0; expected a number > 0"},
      {{{"shear_links", 1}}, "/shear_links = 1; expected true or false"},
      {{{"position_iterations", 0}}, "/position_iterations = 0; expected an integer in [1, 10000]"},
      {{{"air_density_kg_per_m3", "air"}},
       "/air_density_kg_per_m3 = \"air\"; expected a number >= 0"},
      {nlohmann::json::array({1, 2}), "the component entry is [1,2]; expected a JSON object"},
  };
  for (const auto& c : cases) {
    EXPECT_EQ(CreateError(c.entry), "model/bullet_som: " + c.message) << c.entry.dump();
  }
}

// Extra node masses carry weight and inertia: the same extra mass on every free node is the
// cloth with that much more total mass; on the bottom row only (a hem) it changes the swing;
// the inverse masses say so; zeros are bit-identical to none.
TEST(BulletSomMass, ExtraNodeMassIsInertiaAndWeight) {
  const int n = 25;
  Params heavier;
  const double extra_total = 0.01;
  heavier.mass_kg += extra_total;
  BulletCloth extra(Square(5), Params{}), dense(Square(5), heavier), plain(Square(5), Params{}), zero(Square(5), Params{});
  Eigen::VectorXd m = Eigen::VectorXd::Constant(n, extra_total / n);
  extra.SetExtraNodeMass(m);
  zero.SetExtraNodeMass(Eigen::VectorXd::Zero(n));
  for (BulletCloth* c : {&extra, &dense, &plain, &zero}) c->ResetFlat(kWidth);
  EXPECT_NEAR(1.0 / extra.InverseMass(0), Params{}.mass_kg / n + extra_total / n, 1e-15);  // kept across reset
  for (int s = 0; s < 100; ++s) {
    for (BulletCloth* c : {&extra, &dense, &plain, &zero}) {
      mesh::CornerPair g = UpperCorners(*c, c->State());
      g.left_W.y() += 0.002 * std::sin(0.1 * s);
      g.right_W.y() += 0.002 * std::sin(0.1 * s);
      c->Step(g, 0.02);
    }
  }
  EXPECT_LE((extra.State() - dense.State()).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_EQ(zero.State(), plain.State());
  BulletCloth hem(Square(5), Params{}), flat(Square(5), Params{});
  Eigen::VectorXd bottom = Eigen::VectorXd::Zero(n);
  bottom.head(5).setConstant(0.002);
  hem.SetExtraNodeMass(bottom);
  hem.ResetFlat(kWidth);
  flat.ResetFlat(kWidth);
  EXPECT_NEAR(1.0 / hem.InverseMass(2), Params{}.mass_kg / n + 0.002, 1e-15);
  EXPECT_NEAR(1.0 / hem.InverseMass(12), Params{}.mass_kg / n, 1e-15);
  for (int s = 0; s < 100; ++s) {
    for (BulletCloth* c : {&hem, &flat}) {
      mesh::CornerPair g = UpperCorners(*c, c->State());
      g.left_W.y() += 0.002 * std::sin(0.1 * s);
      g.right_W.y() += 0.002 * std::sin(0.1 * s);
      c->Step(g, 0.02);
    }
  }
  EXPECT_GE((hem.State() - flat.State()).cwiseAbs().maxCoeff(), 1e-3);
  EXPECT_THROW(hem.SetExtraNodeMass(Eigen::VectorXd::Constant(n, -1)), sdk::Error);
}

// mass_distribution "area": each node its share of the cloth's area (1 inside, 1/2 on an edge,
// 1/4 at a corner of M/((n_r-1)(n_c-1))), as the FEM SOM lumps it, so that a 5 x 5 and a 9 x 9
// mesh are one cloth: swung alike, their lower corners follow each other more closely than with
// Bullet's M/N on every node, whose edges (a fifth of a 5 x 5's mass on its bottom row against
// an eighth of the cloth's area) make the coarse cloth bottom-heavy.
TEST(BulletSomMass, AreaDistributionIsTheSameClothAtAnyMesh) {
  Options area5 = Square(5);
  area5.mass_distribution = MassDistribution::kArea;
  BulletCloth a5(area5, Params{});
  a5.ResetFlat(kWidth);
  const double cell = Params{}.mass_kg / 16;
  EXPECT_NEAR(1.0 / a5.InverseMass(12), cell, 1e-15);         // inside
  EXPECT_NEAR(1.0 / a5.InverseMass(2), cell / 2, 1e-15);      // bottom edge
  EXPECT_NEAR(1.0 / a5.InverseMass(0), cell / 4, 1e-15);      // bottom corner
  EXPECT_NEAR(1.0 / a5.InverseMass(10), cell / 2, 1e-15);     // side edge
  EXPECT_EQ(a5.InverseMass(a5.grid().upper_left()), 0.0);      // grasped: kinematic
  double free_mass = 0.0;
  for (int k = 0; k < a5.num_nodes(); ++k) {
    if (a5.InverseMass(k) > 0) free_mass += 1.0 / a5.InverseMass(k);
  }
  EXPECT_NEAR(free_mass, Params{}.mass_kg - 2 * cell / 4, 1e-15);  // the corners' share: the gripper's

  // The lower corners of the two meshes under the same swing, RMS over 4 s.
  auto lower_corner_gap = [](MassDistribution distribution) {
    Options coarse = Square(5), fine = Square(9);
    coarse.mass_distribution = fine.mass_distribution = distribution;
    BulletCloth c(coarse, Params{}), f(fine, Params{});
    c.ResetFlat(kWidth);
    f.ResetFlat(kWidth);
    const mesh::CornerPair start = UpperCorners(c, c.State());
    double sum = 0.0;
    int count = 0;
    for (int s = 1; s <= 200; ++s) {
      const mesh::CornerPair g = Swing(start, 0.02 * s);
      c.Step(g, 0.02);
      f.Step(g, 0.02);
      for (const auto& [kc, kf] : {std::pair{0, 0}, std::pair{4, 8}}) {
        sum += (Position(c.State(), c.num_nodes(), kc) - Position(f.State(), f.num_nodes(), kf)).squaredNorm();
        ++count;
      }
    }
    return std::sqrt(sum / count);
  };
  const double uniform = lower_corner_gap(MassDistribution::kUniform);
  const double area = lower_corner_gap(MassDistribution::kArea);
  std::printf("lower corners, 5 x 5 against 9 x 9, RMS: uniform %.2f mm, area %.2f mm\n", 1e3 * uniform, 1e3 * area);
  EXPECT_LT(area, 0.8 * uniform);
}

}  // namespace
}  // namespace clothmpc::bullet_som
