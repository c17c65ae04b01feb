// Physics of the inextensible FEM cloth (docs/method.md §3), each with a stated tolerance.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <random>

#include <Eigen/Dense>

#include "clothmpc/mesh/mesh.h"
#include "band_ldlt.h"
#include "fem_cloth.h"

namespace clothmpc::fem_som {
namespace {

constexpr double kPi = 3.14159265358979323846;

struct Cloth {
  mesh::Grid grid;
  Eigen::VectorXd x0;
  FemCloth fem;
  explicit Cloth(int n, FemParameters p = {})
      : grid{n, n},
        x0(mesh::InitialStateFromLowerCorners(grid, {-0.15, -0.4, -0.05}, {0.15, -0.4, -0.05})),
        fem(n, n, x0.head(3 * n * n), {n * n - n, n * n - 1}, p) {}
  Eigen::VectorXd Grasp(double dy, double dz = 0) const {
    const int N = grid.num_nodes();
    Eigen::VectorXd t(6);
    for (int i = 0; i < 2; ++i) {
      const int k = i == 0 ? grid.upper_left() : grid.upper_right();
      t.segment<3>(3 * i) << x0[k], x0[N + k] + dy, x0[2 * N + k] + dz;
    }
    return t;
  }
};

TEST(FemSom, FlatStartNeedsNoRepeatedFirstStep) {
  Cloth c(10);
  c.fem.Step(c.Grasp(0), 0.02, {});
  EXPECT_TRUE(c.fem.positions().allFinite());
  EXPECT_LE(c.fem.MaxConstraintErrorPercent(), 0.1 + 1e-9);
  // Held by its two upper corners only, the top edge starts to sag between them (the vertical
  // sheet itself is already stretched out and cannot lengthen).
  const int top_middle = 9 * 10 + 4;
  EXPECT_LT(c.fem.positions()[200 + top_middle], c.x0[200 + top_middle] - 5e-5);
}

TEST(FemSom, ConstraintsHoldOverASwing) {
  for (int n : {10, 13}) {
    Cloth c(n);
    double worst = 0;
    int iterations = 0, most_iterations = 0;
    // 10 s for n 10; 2 s for n 13 (the suite's time budget; the benchmark runs longer).
    const int steps = n == 10 ? 500 : 100;
    for (int k = 1; k <= steps; ++k) {
      const double t = 0.02 * k;
      c.fem.Step(c.Grasp(0.08 * std::sin(2 * kPi * 0.5 * t), 0.03 * std::sin(2 * kPi * 0.3 * t)), 0.02, {});
      // Every step, not only the last: the projection meets its tolerance each time.
      worst = std::max(worst, c.fem.MaxConstraintErrorPercent());
      iterations += c.fem.last_projection_iterations();
      most_iterations = std::max(most_iterations, c.fem.last_projection_iterations());
    }
    // The projection stops at 0.1 % (relative to each constraint's reference value).
    EXPECT_LE(worst, 0.1 + 1e-6) << "n " << n;
    // ... within its usual number of Newton iterations (this swing: 5.6 per step at n 10,
    // 10.5 at n 13 in its first 2 s, at most 13 and 25), far from the cap of 50: a
    // factorisation that lost accuracy would show here first, as a slower fall of the error.
    std::printf("n %d: %.2f iterations per step, at most %d\n", n, double(iterations) / steps, most_iterations);
    EXPECT_LE(iterations, (n == 10 ? 6.5 : 12) * steps) << "n " << n;
    EXPECT_LE(most_iterations, 30) << "n " << n;
    // Boundary edges therefore keep their length to 0.05 % (the constraint is the square).
    const int N = n * n;
    for (int cidx = 0; cidx + 1 < n; ++cidx) {
      const Eigen::Vector3d a(c.fem.positions()[cidx], c.fem.positions()[N + cidx], c.fem.positions()[2 * N + cidx]);
      const Eigen::Vector3d b(c.fem.positions()[cidx + 1], c.fem.positions()[N + cidx + 1], c.fem.positions()[2 * N + cidx + 1]);
      EXPECT_NEAR((a - b).norm(), 0.3 / (n - 1), 0.3 / (n - 1) * 6e-4) << "n " << n;
    }
  }
}

TEST(FemSom, EnergyDecaysWithDampingAndNoInput) {
  Cloth c(10);
  for (int k = 1; k <= 50; ++k) c.fem.Step(c.Grasp(0.1 * std::sin(kPi * k / 50.0)), 0.02, {});
  const double e0 = c.fem.Energy();
  auto kinetic = [&] {
    const double v2 = c.fem.velocities().cwiseAbs2().reshaped(100, 3).rowwise().sum().dot(c.fem.lumped_mass());
    return 0.5 * 0.2 * v2;
  };
  const double ke0 = kinetic();
  double ke_late = 0;
  for (int k = 1; k <= 250; ++k) {
    c.fem.Step(c.Grasp(0), 0.02, {});
    if (k > 150) ke_late = std::max(ke_late, kinetic());
  }
  // Held still, the damped cloth (α = 1.5 /s) loses its motion: 3 to 5 s after the swing the
  // kinetic energy stays below 5 % of what it was when the grasp stopped, and the total
  // energy ends below where the hold began. What remains is the jitter of the projection,
  // which stops anywhere within its 0.1 % tolerance each step (~1e-6 J here).
  EXPECT_LT(ke_late, 0.05 * ke0) << "kinetic energy at the stop: " << ke0;
  EXPECT_LT(c.fem.Energy(), e0);
}

TEST(FemSom, HangingRestShapeIsSymmetric) {
  Cloth c(10);
  for (int k = 0; k < 250; ++k) c.fem.Step(c.Grasp(0), 0.02, {});
  const int n = 10, N = 100;
  const Eigen::VectorXd& p = c.fem.positions();
  for (int r = 0; r < n; ++r) {
    for (int col = 0; col < n; ++col) {
      const int k = r * n + col, m = r * n + (n - 1 - col);
      // Mirror about x = 0: x flips sign, z equal. The projection stops at 0.1 % of each
      // constraint, which leaves up to ~0.1 % of the 0.3 m cloth (0.3 mm) of asymmetry;
      // measured 0.2 mm.
      EXPECT_NEAR(p[k], -p[m], 3e-4);
      EXPECT_NEAR(p[2 * N + k], p[2 * N + m], 3e-4);
    }
  }
}

TEST(FemSom, StepConvergesWhenTheInternalStepHalves) {
  auto run = [](int substeps) {
    FemParameters p;
    p.substeps = substeps;
    p.tolerance_percent = 1e-4;  // so that the projection error does not mask the time error
    Cloth c(7, p);
    for (int k = 1; k <= 25; ++k) c.fem.Step(c.Grasp(0.05 * std::sin(kPi * k / 25.0)), 0.02, {});
    return Eigen::VectorXd(c.fem.positions());
  };
  const Eigen::VectorXd x1 = run(1), x2 = run(2), x4 = run(4), x8 = run(8);
  const double e1 = (x1 - x2).norm(), e2 = (x2 - x4).norm(), e3 = (x4 - x8).norm();
  // Implicit Euler is first order: each halving roughly halves the change.
  EXPECT_LT(e2, 0.75 * e1);
  EXPECT_LT(e3, 0.75 * e2);
}

TEST(FemSom, SmallestMeshAndExternalForce) {
  Cloth c(3);
  Eigen::VectorXd f = Eigen::VectorXd::Zero(27);
  f.segment(9, 9).setConstant(0.05);  // +y on every node
  c.fem.Step(c.Grasp(0), 0.02, f);
  Cloth d(3);
  d.fem.Step(d.Grasp(0), 0.02, {});
  EXPECT_GT(c.fem.positions()[9 + 0], d.fem.positions()[9 + 0]);
}

}  // namespace
}  // namespace clothmpc::fem_som

namespace clothmpc::fem_som {
namespace {

// Extra node masses carry weight and inertia: a uniform extra mass of Δρ × the lumped area of
// every node is the same cloth as one of density ρ + Δρ and gravitational density δ + Δρ
// (the damping α M is not mass-proportional in ρ, so it is the same in both). The projection's
// Levenberg shift sees the two mass scalings differently, and the inextensible cloth amplifies
// any difference over a swing (docs/models.md), so the two are compared over the first
// steps, where they agree to the projection's tolerance.
TEST(FemSom, ExtraNodeMassIsInertiaAndWeight) {
  FemParameters p;
  p.tolerance_percent = 0.01;
  Cloth extra(6, p);
  FemParameters heavier = p;
  const double d_rho = 0.3;
  heavier.rho_kg_per_m2 += d_rho;
  heavier.delta_kg_per_m2 += d_rho;
  Cloth dense(6, heavier);
  extra.fem.SetExtraNodeMass(d_rho * extra.fem.lumped_mass());
  for (int s = 0; s < 5; ++s) {
    const double dy = 0.05 * std::sin(2 * kPi * 1.5 * 0.02 * s);
    extra.fem.Step(extra.Grasp(dy), 0.02, {});
    dense.fem.Step(dense.Grasp(dy), 0.02, {});
  }
  EXPECT_LE((extra.fem.positions() - dense.fem.positions()).cwiseAbs().maxCoeff(), 2e-5);
  EXPECT_NEAR(extra.fem.Energy(), dense.fem.Energy(), 1e-4 * std::abs(dense.fem.Energy()));
  // Against the same cloth without the mass, the swing differs by centimetres-scale motion.
  Cloth light(6, p);
  for (int s = 0; s < 50; ++s) light.fem.Step(light.Grasp(0.05 * std::sin(2 * kPi * 1.5 * 0.02 * s)), 0.02, {});
  EXPECT_GE((light.fem.positions() - dense.fem.positions()).cwiseAbs().maxCoeff(), 1e-3);
  // A weight only on the bottom row (a hem) is not a density: it changes the swing.
  Cloth hem(6, p);
  Eigen::VectorXd m = Eigen::VectorXd::Zero(36);
  m.head(6).setConstant(0.002);
  hem.fem.SetExtraNodeMass(m);
  Cloth plain(6, p);
  for (int s = 0; s < 50; ++s) {
    const double dy = 0.05 * std::sin(2 * kPi * 1.5 * 0.02 * s);
    hem.fem.Step(hem.Grasp(dy), 0.02, {});
    plain.fem.Step(plain.Grasp(dy), 0.02, {});
  }
  EXPECT_GE((hem.fem.positions() - plain.fem.positions()).cwiseAbs().maxCoeff(), 1e-3);
  EXPECT_THROW(hem.fem.SetExtraNodeMass(Eigen::VectorXd::Constant(36, -1)), std::invalid_argument);
  EXPECT_THROW(hem.fem.SetExtraNodeMass(Eigen::VectorXd::Zero(3)), std::invalid_argument);
}

// The row-at-a-time band LDLᵀ that src/band_ldlt.h blocks (each L(i, j) one Eigen dot
// product of row i's w = L D with row j of L): the blocked factor must equal it bit for bit.
std::vector<double> RowAtATimeLdlt(std::vector<double> band, int m, int b, std::vector<double>* pivots = nullptr) {
  std::vector<double> d(m), w(b + 1);
  const auto dot = [](const double* x, const double* y, int n) {
    return Eigen::Map<const Eigen::VectorXd>(x, n).dot(Eigen::Map<const Eigen::VectorXd>(y, n));
  };
  for (int i = 0; i < m; ++i) {
    double* Li = &band[static_cast<size_t>(i) * (b + 1)];
    const int lo = std::max(0, i - b);
    for (int j = lo; j < i; ++j) {
      const double* Lj = &band[static_cast<size_t>(j) * (b + 1)];
      double s = Li[j - i + b];
      if (j > lo) s -= dot(&w[0], &Lj[lo - j + b], j - lo);
      Li[j - i + b] = s / d[j];
      w[j - lo] = Li[j - i + b] * d[j];
    }
    d[i] = Li[b] - (i > lo ? dot(&w[0], &Li[lo - i + b], i - lo) : 0.0);
  }
  if (pivots != nullptr) *pivots = d;
  return band;
}

// The row-at-a-time solve of L D Lᵀ x = rhs with that factor (each row's forward sum in
// column order, each x(k)'s back updates from the last row up), which BandLdlt::Solve does
// four rows at a time: it must give the same x bit for bit.
Eigen::VectorXd RowAtATimeSolve(const BandLdlt& factor, Eigen::VectorXd x) {
  const int m = factor.size(), b = factor.bandwidth();
  const double* band = factor.values();
  for (int i = 0; i < m; ++i) {
    for (int k = std::max(0, i - b); k < i; ++k) x[i] -= band[factor.Index(i, k)] * x[k];
  }
  for (int i = 0; i < m; ++i) x[i] /= factor.pivots()[i];
  for (int i = m - 1; i >= 0; --i) {
    for (int k = std::max(0, i - b); k < i; ++k) x[k] -= band[factor.Index(i, k)] * x[i];
  }
  return x;
}

// That factorisation in place of BandLdlt::Factorise (FemCloth::SetSchurFactorisation).
bool RowAtATimeFactorisation(BandLdlt& band) {
  std::vector<double> d;
  const std::vector<double> l =
      RowAtATimeLdlt(std::vector<double>(band.values(), band.values() + band.num_values()), band.size(), band.bandwidth(), &d);
  std::copy(l.begin(), l.end(), band.values());
  std::copy(d.begin(), d.end(), band.pivots());
  return std::none_of(d.begin(), d.end(), [](double v) { return v == 0.0; });
}

// Both kernels of BandLdlt (where the CPU has no AVX, kAvx runs the SSE2 one).
constexpr BandLdlt::Vectors kBothKernels[] = {BandLdlt::Vectors::kSse2, BandLdlt::Vectors::kAvx};

// Bit patterns, so that even the sign of a zero counts.
template <class Range>
std::vector<uint64_t> Bits(const Range& values) {
  std::vector<uint64_t> bits;
  for (const double v : values) {
    uint64_t u;
    std::memcpy(&u, &v, sizeof u);
    bits.push_back(u);
  }
  return bits;
}

// The blocked band LDLᵀ against that and against Eigen's dense LDLT, for sizes that are and
// are not multiples of its block of rows, bandwidths below and above it, and matrices that
// are indefinite (LDLᵀ without pivoting allows negative pivots).
TEST(BandLdlt, BlockedFactorIsTheRowAtATimeOneBitForBit) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> uniform(-1, 1);
  for (const auto& [m, b] : std::vector<std::pair<int, int>>{{1, 0}, {5, 1}, {9, 3}, {17, 8}, {40, 7}, {232, 63}, {101, 30}}) {
    for (const bool indefinite : {false, true}) {
      BandLdlt band;
      band.Resize(m, b);
      Eigen::MatrixXd A = Eigen::MatrixXd::Zero(m, m);
      for (int i = 0; i < m; ++i) {
        for (int j = std::max(0, i - b); j <= i; ++j) {
          const double v = i == j ? (indefinite && i % 4 == 1 ? -1.0 : 1.0) * (b + 2) : uniform(rng);
          A(i, j) = A(j, i) = v;
          band.values()[band.Index(i, j)] = v;
        }
      }
      const std::vector<double> reference =
          RowAtATimeLdlt(std::vector<double>(band.values(), band.values() + band.num_values()), m, b);
      for (const BandLdlt::Vectors vectors : kBothKernels) {
        BandLdlt factor = band;
        ASSERT_TRUE(factor.Factorise(vectors)) << m << " " << b;
        EXPECT_EQ(Bits(std::vector<double>(factor.values(), factor.values() + factor.num_values())), Bits(reference))
            << m << " " << b << " " << indefinite << " kernel " << static_cast<int>(vectors);
      }
      ASSERT_TRUE(band.Factorise());
      const Eigen::VectorXd rhs = Eigen::VectorXd::NullaryExpr(m, [&] { return uniform(rng); });
      Eigen::VectorXd x = rhs;
      band.Solve(x);
      EXPECT_EQ(Bits(x), Bits(RowAtATimeSolve(band, rhs))) << m << " " << b << " " << indefinite;
      const Eigen::VectorXd dense = A.ldlt().solve(rhs);
      EXPECT_LE((A * x - rhs).norm(), 1e-12 * rhs.norm() * (b + 2)) << m << " " << b << " " << indefinite;
      EXPECT_LE((x - dense).norm(), 1e-10 * dense.norm()) << m << " " << b << " " << indefinite;
    }
  }
}

// Rows whose first non-zero lies right of their band start, at every offset modulo 4 (the
// dot products skip the zeros in multiples of 4), including rows with nothing left of the
// diagonal and rows whose envelope starts inside the current block of rows.
TEST(BandLdlt, EnvelopeSkippingFactorIsTheRowAtATimeOneBitForBit) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> uniform(-1, 1);
  for (const auto& [m, b] : std::vector<std::pair<int, int>>{{9, 3}, {40, 7}, {101, 30}, {232, 63}, {415, 80}}) {
    for (int offset = 0; offset < 4; ++offset) {
      BandLdlt band;
      band.Resize(m, b);
      for (int i = 0; i < m; ++i) {
        const int lo = std::max(0, i - b);
        // Gaps of 4 q + offset zeros, some reaching into the diagonal block or the diagonal.
        const int gap = std::min(i - lo, 4 * static_cast<int>(rng() % 4) + offset + (i % 7 == 0 ? b : 0));
        for (int j = lo + gap; j <= i; ++j) band.values()[band.Index(i, j)] = i == j ? (b + 2) * (i % 5 == 1 ? -1.0 : 1.0) : uniform(rng);
      }
      const std::vector<double> reference =
          RowAtATimeLdlt(std::vector<double>(band.values(), band.values() + band.num_values()), m, b);
      for (const BandLdlt::Vectors vectors : kBothKernels) {
        BandLdlt factor = band;
        ASSERT_TRUE(factor.Factorise(vectors)) << m << " " << b;
        const std::vector<double> blocked(factor.values(), factor.values() + factor.num_values());
        for (size_t e = 0; e < blocked.size(); ++e) {
          ASSERT_EQ(blocked[e], reference[e]) << m << " " << b << " offset " << offset << " entry " << e << " row "
                                              << e / (b + 1) << " kernel " << static_cast<int>(vectors);
        }
      }
    }
  }
}

// The matrices the projection factorises (J M⁻¹ Jᵀ of n 10 and n 13 swings, whose rows
// start right of their band at every offset): BandLdlt's factor and pivots are the
// row-at-a-time ones, every bit of every entry from each row's first non-zero on (left of
// it both hold zeros, whose sign BandLdlt leaves as assembled).
TEST(BandLdlt, ProjectionMatricesOfASwingFactoriseBitForBit) {
  for (const int n : {10, 13}) {
    Cloth c(n);
    int compared = 0, rows_with_gaps = 0;
    c.fem.SetSchurFactorisation([&](BandLdlt& band) {
      const BandLdlt matrix = band;
      const bool ok = RowAtATimeFactorisation(band);
      for (const BandLdlt::Vectors vectors : kBothKernels) {
        BandLdlt blocked = matrix;
        EXPECT_TRUE(blocked.Factorise(vectors));
        const int m = band.size(), b = band.bandwidth();
        for (int i = 0; i < m; ++i) {
          const int lo = std::max(0, i - b);
          int first = lo;
          while (first < i && blocked.values()[blocked.Index(i, first)] == 0.0) ++first;
          rows_with_gaps += first > lo;
          for (int j = lo; j <= i; ++j) {
            const double got = blocked.values()[blocked.Index(i, j)], want = band.values()[band.Index(i, j)];
            if (j < first) {
              EXPECT_EQ(got, 0.0) << "n " << n << " (" << i << ", " << j << ")";
              EXPECT_EQ(want, 0.0) << "n " << n << " (" << i << ", " << j << ")";
            } else {
              EXPECT_EQ(Bits(std::vector<double>{got}), Bits(std::vector<double>{want})) << "n " << n << " (" << i << ", " << j << ")";
            }
          }
        }
        EXPECT_EQ(Bits(std::vector<double>(blocked.pivots(), blocked.pivots() + m)),
                  Bits(std::vector<double>(band.pivots(), band.pivots() + m))) << "n " << n;
        // And the solve with that factor.
        Eigen::VectorXd x = Eigen::VectorXd::LinSpaced(m, -1.0, 1.0);
        const Eigen::VectorXd solved = RowAtATimeSolve(blocked, x);
        blocked.Solve(x);
        EXPECT_EQ(Bits(x), Bits(solved)) << "n " << n;
      }
      ++compared;
      return ok;
    });
    for (int k = 1; k <= 10; ++k) c.fem.Step(c.Grasp(0.08 * std::sin(2 * kPi * 0.5 * 0.02 * k), 0.01 * k), 0.02, {});
    EXPECT_GE(compared, 10 * 5) << "n " << n;
    // At least half the rows start right of their band (counted once per kernel).
    EXPECT_GE(rows_with_gaps, compared * c.fem.num_constraints()) << "n " << n;
    if (HasFailure()) break;
  }
}

// A 2 s swing of the n 10 cloth with BandLdlt and with the row-at-a-time factorisation:
// every state bit for bit the same.
TEST(FemSom, SwingIsTheOneOfTheRowAtATimeFactorBitForBit) {
  Cloth fast(10), sse2(10), reference(10);
  sse2.fem.SetSchurFactorisation([](BandLdlt& band) { return band.Factorise(BandLdlt::Vectors::kSse2); });
  reference.fem.SetSchurFactorisation(RowAtATimeFactorisation);
  for (int k = 1; k <= 100; ++k) {
    const double t = 0.02 * k;
    const Eigen::VectorXd grasp = fast.Grasp(0.08 * std::sin(2 * kPi * 0.5 * t), 0.03 * std::sin(2 * kPi * 0.3 * t));
    for (Cloth* c : {&fast, &sse2, &reference}) c->fem.Step(grasp, 0.02, {});
    for (const Cloth* c : {&fast, &sse2}) {
      ASSERT_EQ(Bits(c->fem.positions()), Bits(reference.fem.positions())) << "step " << k;
      ASSERT_EQ(Bits(c->fem.velocities()), Bits(reference.fem.velocities())) << "step " << k;
    }
  }
  EXPECT_GT((fast.fem.positions() - fast.x0.head(300)).cwiseAbs().maxCoeff(), 0.01);  // it did swing
}

TEST(FemSom, ZeroExtraNodeMassIsBitIdentical) {
  Cloth a(5), b(5);
  b.fem.SetExtraNodeMass(Eigen::VectorXd::Zero(25));
  for (int s = 0; s < 20; ++s) {
    a.fem.Step(a.Grasp(0.002 * s), 0.02, {});
    b.fem.Step(b.Grasp(0.002 * s), 0.02, {});
  }
  EXPECT_EQ(a.fem.positions(), b.fem.positions());
}

}  // namespace
}  // namespace clothmpc::fem_som
