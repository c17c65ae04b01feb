// The dataset's pieces that do not need a model: the noise estimate on uniform and on camera
// frame times (against a known σ), and time-cut blocks.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "clothmpc/diagnose/dataset.h"
#include "clothmpc/runner/replay.h"

namespace clothmpc::diagnose {
namespace {

// 3N x T positions of a smooth motion (a slow swing, cubic-smooth over five frames at 20 ms)
// plus white noise σ, at the times t.
Eigen::MatrixXd Noisy(const std::vector<double>& t, double sigma, uint64_t seed, double swing_hz = 0.5) {
  std::mt19937_64 g(seed);
  std::normal_distribution<double> n(0.0, sigma);
  Eigen::MatrixXd p(30, static_cast<Eigen::Index>(t.size()));
  for (Eigen::Index k = 0; k < p.cols(); ++k) {
    for (Eigen::Index i = 0; i < p.rows(); ++i) {
      p(i, k) = 0.05 * std::sin(2 * M_PI * swing_hz * t[static_cast<size_t>(k)] + 0.3 * static_cast<double>(i)) + n(g);
    }
  }
  return p;
}

TEST(NoiseSigma, DividedDifferencesAreTheFourthDifferencesOnUniformFrames) {
  std::vector<double> t;
  for (int k = 0; k < 300; ++k) t.push_back(0.02 * k);
  const Eigen::MatrixXd p = Noisy(t, 0.002, 1);
  EXPECT_NEAR(NoiseSigmaAt(p, t), NoiseSigma(p), 1e-9 * NoiseSigma(p));
  EXPECT_NEAR(NoiseSigma(p), 0.002, 0.0002);
}

TEST(NoiseSigma, ReadsTheNoiseOnCameraFrameTimes) {
  // Frame intervals jittered in [80, 125] ms, 2 % of the frames lost: σ within 10 % for 1-4 mm.
  std::mt19937_64 g(5);
  std::uniform_real_distribution<double> dt(0.08, 0.125), drop(0, 1);
  std::vector<double> t = {0.0};
  while (t.size() < 400) {
    const double next = t.back() + dt(g);
    if (drop(g) < 0.02) {
      t.push_back(next + dt(g));
    } else {
      t.push_back(next);
    }
  }
  for (double sigma : {0.001, 0.002, 0.004}) {
    const Eigen::MatrixXd p = Noisy(t, sigma, 7, 0.2);
    EXPECT_NEAR(NoiseSigmaAt(p, t), sigma, 0.1 * sigma) << sigma;
  }
  // Without noise the estimate is the motion's leak only, far below a millimetre.
  EXPECT_LT(NoiseSigmaAt(Noisy(t, 0.0, 7, 0.2), t), 1e-4);
}

TEST(RigidBaseline, IsZeroWhenTheLowerCornersMoveWithTheDriveAndMeasuresTheirLag) {
  // A 2 x 2 cloth: lower corners 0, 1; upper 2, 3. The drive moves 1 cm a frame along x; the
  // lower corners follow it exactly, then one frame late.
  runner::ReplayResult r;
  r.grid = {2, 2};
  const int T = 20, n = 4;
  r.real = Eigen::MatrixXd::Zero(3 * n, T);
  r.model = r.real;
  r.input = Eigen::MatrixXd::Zero(6, T);
  for (int t = 0; t < T; ++t) {
    r.input(0, t) = 0.01 * t;          // upper left x
    r.input(3, t) = 0.3 + 0.01 * t;    // upper right x
    r.real(0, t) = 0.01 * t;           // lower left follows
    r.real(1, t) = 0.3 + 0.01 * t;
    r.real(2 * n + 0, t) = r.real(2 * n + 1, t) = -0.3;
    r.input(2, t) = r.input(5, t) = 0.0;
  }
  EXPECT_LT(RigidCornerSquaredError(r).maxCoeff(), 1e-24);
  for (int t = 1; t < T; ++t) r.real(0, t) = 0.01 * (t - 1);  // the left corner one frame late
  const Eigen::VectorXd e = RigidCornerSquaredError(r);
  EXPECT_NEAR(e[0], 0.0, 1e-24);
  EXPECT_NEAR(e[5], 0.5 * 0.01 * 0.01, 1e-12) << "mean over the two corners of the squared 1 cm";
}

}  // namespace
}  // namespace clothmpc::diagnose
