// The statistics of the discrepancy workflow against closed forms.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "clothmpc/diagnose/dataset.h"
#include "clothmpc/diagnose/stats.h"

namespace clothmpc::diagnose {
namespace {

TEST(Wilcoxon, AllBetterIsTwoToTheMinusN) {
  // Every difference positive: W+ is the largest value, reached by 1 of 2^n sign patterns.
  std::vector<double> before = {5, 6, 7, 8, 9, 10}, after = {4, 4.5, 6, 6.5, 8, 7};
  EXPECT_DOUBLE_EQ(WilcoxonSignedRankP(before, after), 1.0 / 64);
}

TEST(Wilcoxon, SmallestRankWorseMatchesTheTable) {
  // n = 5, the smallest |d| negative: W+ = 15 - 1 = 14; patterns with W+ >= 14 are {all +} and
  // {rank 1 -}: p = 2/32.
  std::vector<double> before = {1.0, 2.0, 3.0, 4.0, 5.0}, after = {1.1, 1.0, 1.0, 1.0, 1.0};
  EXPECT_DOUBLE_EQ(WilcoxonSignedRankP(before, after), 2.0 / 32);
}

TEST(Wilcoxon, NoDifferenceIsOne) { EXPECT_EQ(WilcoxonSignedRankP({1, 2}, {1, 2}), 1.0); }

TEST(Wilcoxon, SymmetricNullIsAboutHalf) {
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0, 1);
  std::vector<double> a, b;
  for (int i = 0; i < 40; ++i) a.push_back(n(rng)), b.push_back(n(rng));
  const double p = WilcoxonSignedRankP(a, b);
  EXPECT_GT(p, 0.05);  // a fixed seed: no effect, no significance
  EXPECT_LT(p, 0.95);
}

TEST(Lag, CrossCorrelationFindsAFractionalShift) {
  // y is x delayed by 2.5 steps: x(t) = y(t + 2.5)... the peak of Σ x(t) y(t - τ) is at τ = -2.5.
  const int T = 400;
  Eigen::MatrixXd x(1, T), y(1, T);
  for (int t = 0; t < T; ++t) {
    x(0, t) = std::sin(0.07 * t) + 0.5 * std::sin(0.19 * t);
    y(0, t) = std::sin(0.07 * (t - 2.5)) + 0.5 * std::sin(0.19 * (t - 2.5));
  }
  const Eigen::VectorXd c = CrossCorrelation(y, x, 10);
  EXPECT_NEAR(PeakLag(c, 10), 2.5, 0.1);  // y(t) = x(t - 2.5): y trails x by 2.5 steps
}

TEST(Spectrum, PeakFrequencyAndDamping) {
  // A damped oscillation at 1.3 Hz, ζ = 0.05, sampled at 50 Hz for 20 s.
  const double dt = 0.02, f0 = 1.3, zeta = 0.05, w = 2 * M_PI * f0;
  const int T = 1000;
  Eigen::MatrixXd x(1, T);
  for (int t = 0; t < T; ++t) x(0, t) = std::exp(-zeta * w * t * dt) * std::cos(w * std::sqrt(1 - zeta * zeta) * t * dt);
  const Eigen::VectorXd f = Eigen::VectorXd::LinSpaced(400, 0.1, 4.09);
  const SpectralPeak p = Peak(PowerSpectrum(x, dt, f), f);
  EXPECT_NEAR(p.frequency_hz, f0, 0.02);
  EXPECT_NEAR(p.damping_ratio, zeta, 0.02);  // the Hann window widens the line a little
}

TEST(Noise, FourthDifferencesRecoverSigmaUnderMotion) {
  // A cubic motion plus white noise of 1 mm: the 4th differences see only the noise.
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0, 1e-3);
  Eigen::MatrixXd p(6, 500);
  for (int t = 0; t < 500; ++t) {
    const double s = t * 0.02;
    for (int r = 0; r < 6; ++r) p(r, t) = 0.1 * s * s * s - 0.2 * s + r + n(rng);
  }
  EXPECT_NEAR(NoiseSigma(p), 1e-3, 0.1e-3);
}

TEST(Correlation, SpearmanOfAMonotoneMapIsOne) {
  Eigen::VectorXd a(5), b(5);
  a << 1, 2, 3, 4, 5;
  b << 1, 8, 27, 64, 125;
  EXPECT_NEAR(SpearmanCorrelation(a, b), 1.0, 1e-12);
  EXPECT_LT(Correlation(a, b), 1.0);
}

}  // namespace
}  // namespace clothmpc::diagnose
