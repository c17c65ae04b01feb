// REPS (docs/method.md §4.1) on problems with known answers: a quadratic reward, the dual against
// its closed-form optimality condition and a brute-force minimisation, resume = uninterrupted.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <unistd.h>
#include <sstream>

#include "clothmpc/common/error.h"
#include "clothmpc/learn/nlopt_learner.h"
#include "clothmpc/learn/reps.h"
#include "clothmpc/learn/thread_pool.h"

namespace clothmpc::learn {
namespace {

namespace fs = std::filesystem;

const Eigen::Vector3d kOptimum(1.0, -2.0, 0.5);

double Quadratic(const Eigen::VectorXd& x, int) {
  const Eigen::Vector3d w(1.0, 4.0, 0.5);
  return -(x - kOptimum).cwiseAbs2().dot(w);
}

fs::path TempDir(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("clothmpc_learn_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  return p;
}

std::string Slurp(const fs::path& f) {
  std::ifstream in(f);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

RepsOptions Small(int epochs) {
  RepsOptions o;
  o.samples = 30;
  o.epochs = epochs;
  o.seed = 7;
  return o;
}

TEST(Reps, ConvergesToTheOptimumOfAQuadratic) {
  RepsOptions o = Small(60);
  o.threads = 2;
  const RepsResult r = RunReps(Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity(), Quadratic, nullptr, o);
  // The KL bound shrinks Σ geometrically; 60 epochs of 30 samples bring μ within 2 cm of the
  // optimum on every axis (measured ~1e-3) and the reward of μ within 1e-3 of 0.
  EXPECT_LT((r.mean - kOptimum).cwiseAbs().maxCoeff(), 0.02) << r.mean.transpose();
  EXPECT_GT(Quadratic(r.mean, 0), -1e-3);
  EXPECT_LT(r.cov.trace(), 1e-2) << "the search distribution did not contract";
  ASSERT_EQ(r.epochs.size(), 60u);
  EXPECT_GT(r.epochs.back().mean_theta_reward, r.epochs.front().mean_theta_reward);
  EXPECT_EQ(r.rollouts, 60 * 31);  // M per epoch + the mean's evaluation
}

TEST(Reps, RedrawsSamplesThatBreakTheConstraint) {
  RepsOptions o = Small(40);
  std::atomic<bool> broke{false};
  auto reward = [&](const Eigen::VectorXd& x, int) {
    if (x[0] > 0.5) broke = true;
    return Quadratic(x, 0);
  };
  const RepsResult r = RunReps(Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity(), reward,
                               [](const Eigen::VectorXd& x) { return x[0] <= 0.5; }, o);
  EXPECT_FALSE(broke) << "a sample outside the constraint was rolled out";
  // The constrained optimum is x0 = 0.5 (the bound), the others as before.
  EXPECT_NEAR(r.mean[0], 0.5, 0.03);
  EXPECT_LE(r.mean[0], 0.5);  // a weighted mean of feasible samples
  EXPECT_NEAR(r.mean[1], -2.0, 0.03);
}

TEST(Reps, RepeatsAnEpochWhoseRewardsAreAllSaturated) {
  RepsOptions o = Small(2);
  o.min_reward = -100;
  std::atomic<int> calls{0};
  // The first two draws of 30 are all below minRwd: the first epoch is repeated twice.
  auto reward = [&](const Eigen::VectorXd& x, int) { return calls++ < 60 ? -1e9 : Quadratic(x, 0); };
  const RepsResult r = RunReps(Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity(), reward, nullptr, o);
  ASSERT_EQ(r.epochs.size(), 2u);
  EXPECT_EQ(r.epochs[0].repeats, 2);
  EXPECT_EQ(r.epochs[1].repeats, 0);
  EXPECT_GT(r.epochs[0].best_reward, -100);
}

TEST(Reps, FailsWithAClearMessageWhenNoSampleIsFeasible) {
  RepsOptions o = Small(1);
  o.max_redraws = 100;
  try {
    RunReps(Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity(), Quadratic,
            [](const Eigen::VectorXd& x) { return x[0] > 50; }, o);
    FAIL() << "no exception";
  } catch (const RuntimeError& e) {
    EXPECT_NE(std::string(e.what()).find("no sample satisfied the constraints in 100 draws"), std::string::npos) << e.what();
  }
}

TEST(RepsDual, DerivativeMatchesFiniteDifferences) {
  const Eigen::VectorXd r = (Eigen::VectorXd(6) << -3, -10, -4.5, -80, -3.2, -12).finished();
  for (double eta : {0.05, 0.7, 3.0, 40.0}) {
    double g = 0;
    RepsDual(r, eta, 0.5, &g);
    const double h = 1e-6 * eta;
    const double fd = (RepsDual(r, eta + h, 0.5) - RepsDual(r, eta - h, 0.5)) / (2 * h);
    EXPECT_NEAR(g, fd, 1e-6 * (1 + std::abs(fd))) << "eta " << eta;
  }
}

// Two rewards {0, −Δ}: at the optimum the normalised weights p = (1, w)/(1 + w) have
// KL(p‖uniform) = ε (g'(η) = ε − KL), i.e. the binary entropy H(p) = log 2 − ε, whose root
// gives w and then η = −Δ / log w in closed form.
TEST(RepsDual, TwoRewardsMatchTheClosedForm) {
  const double delta = 3.0, eps = 0.5;
  double lo = 1e-12, hi = 0.5;  // H is increasing on (0, 1/2)
  auto entropy = [](double p) { return -p * std::log(p) - (1 - p) * std::log(1 - p); };
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (entropy(mid) < std::log(2.0) - eps ? lo : hi) = mid;
  }
  const double p = 0.5 * (lo + hi), w = p / (1 - p);
  const double eta_closed = -delta / std::log(w);
  const double eta = SolveRepsDual(Eigen::Vector2d(0.0, -delta), eps);
  EXPECT_NEAR(eta, eta_closed, 1e-6 * eta_closed);
}

TEST(RepsDual, MatchesABruteForceMinimisation) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-200.0, -1.0);
  for (int trial = 0; trial < 5; ++trial) {
    Eigen::VectorXd r(100);
    for (int i = 0; i < r.size(); ++i) r[i] = u(rng);
    // Brute force: a log grid of 200001 points on [5e-4, 100].
    double best_eta = 0, best = std::numeric_limits<double>::infinity();
    for (int k = 0; k <= 200000; ++k) {
      const double eta = 5e-4 * std::pow(100 / 5e-4, k / 200000.0);
      const double g = RepsDual(r, eta, 0.5);
      if (g < best) best = g, best_eta = eta;
    }
    const double eta = SolveRepsDual(r, 0.5);
    // The grid step is 6e-5 relative; the dual is flat near its minimum, so compare values
    // tightly and η to the grid's resolution.
    EXPECT_LE(RepsDual(r, eta, 0.5), best + 1e-9 * std::abs(best));
    EXPECT_NEAR(eta, best_eta, 1e-3 * best_eta);
  }
}

TEST(RepsDual, EqualRewardsGiveTheLowerBound) {
  // g(η) = η ε + R: increasing, so the minimiser is the lower bound of the box.
  EXPECT_NEAR(SolveRepsDual(Eigen::VectorXd::Constant(10, -4.0), 0.5), 5e-4, 1e-12);
}

TEST(RepsUpdate, WeightedMeanAndCovarianceWithZ) {
  Eigen::MatrixXd s(3, 2);
  s << 0, 0, 2, 0, 0, 4;
  const Eigen::Vector3d d(1, 1, 2);
  Eigen::VectorXd mean;
  Eigen::MatrixXd cov;
  WeightedUpdate(s, d, &mean, &cov);
  EXPECT_NEAR(mean[0], 0.5, 1e-15);
  EXPECT_NEAR(mean[1], 2.0, 1e-15);
  // Z = (16 − 6)/4 = 2.5; Σ d (x − μ)² = 1·0.25 + 1·2.25 + 2·0.25 = 3 → cov_xx = 3 / 2.5.
  EXPECT_NEAR(cov(0, 0), 3.0 / (2.5 + 1e-9), 1e-12);
  EXPECT_NEAR(cov(1, 1), (4.0 + 4.0 + 8.0) / (2.5 + 1e-9), 1e-12);
  EXPECT_NEAR(cov(0, 1), (1 * -0.5 * -2 + 1 * 1.5 * -2 + 2 * -0.5 * 2) / (2.5 + 1e-9), 1e-12);
}

TEST(Reps, ResumeGivesTheSameResultAsAnUninterruptedRun) {
  const fs::path a = TempDir("a"), b = TempDir("b");
  RepsOptions o = Small(8);
  o.checkpoint_dir = a;
  const RepsResult whole = RunReps(Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity(), Quadratic, nullptr, o);
  // Interrupted: 5 epochs, then epoch 5 "killed" after its samples were written (its
  // distribution file is what marks it complete), then a second invocation to 8 epochs.
  o.checkpoint_dir = b;
  o.epochs = 5;
  RunReps(Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity(), Quadratic, nullptr, o);
  fs::remove(b / "epoch_0005_distribution.csv");
  o.epochs = 8;
  o.threads = 3;  // a different -j does not change the numbers
  const RepsResult resumed = RunReps(Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity(), Quadratic, nullptr, o);
  EXPECT_EQ(resumed.resumed_from, 4);
  EXPECT_EQ(resumed.mean, whole.mean);  // bit for bit
  EXPECT_EQ(resumed.cov, whole.cov);
  EXPECT_EQ(resumed.best_reward, whole.best_reward);
  EXPECT_EQ(resumed.rollouts, whole.rollouts);
  ASSERT_EQ(resumed.epochs.size(), 8u);
  for (int e = 1; e <= 8; ++e) {
    char name[64];
    std::snprintf(name, sizeof(name), "epoch_%04d_samples.csv", e);
    EXPECT_EQ(Slurp(a / name), Slurp(b / name)) << name;
    std::snprintf(name, sizeof(name), "epoch_%04d_distribution.csv", e);
    EXPECT_EQ(Slurp(a / name), Slurp(b / name)) << name;
  }
  // A finished run resumed again does nothing and returns the same distribution.
  const RepsResult again = RunReps(Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity(), Quadratic, nullptr, o);
  EXPECT_EQ(again.resumed_from, 8);
  EXPECT_EQ(again.mean, whole.mean);
  fs::remove_all(a);
  fs::remove_all(b);
}

TEST(Reps, RefusesToResumeAnotherProblem) {
  const fs::path a = TempDir("other");
  RepsOptions o = Small(2);
  o.checkpoint_dir = a;
  RunReps(Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity(), Quadratic, nullptr, o);
  EXPECT_THROW(RunReps(Eigen::Vector3d::Ones(), Eigen::Matrix3d::Identity(), Quadratic, nullptr, o), InputError);
  fs::remove_all(a);
}

TEST(Reps, SameSeedSameNumbersAnyThreadCount) {
  RepsOptions o = Small(5);
  const RepsResult one = RunReps(Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity(), Quadratic, nullptr, o);
  o.threads = 4;
  const RepsResult four = RunReps(Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity(), Quadratic, nullptr, o);
  EXPECT_EQ(one.mean, four.mean);
  o.seed = 8;
  const RepsResult other = RunReps(Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity(), Quadratic, nullptr, o);
  EXPECT_NE(one.mean, other.mean);
}

TEST(ThreadPool, RunsEveryJobOnceAndRethrows) {
  ThreadPool pool(3);
  std::vector<int> hits(100, 0);
  pool.ForEach(100, [&](int i, int w) {
    EXPECT_GE(w, 0);
    EXPECT_LT(w, 3);
    ++hits[i];
  });
  for (int h : hits) EXPECT_EQ(h, 1);
  EXPECT_THROW(pool.ForEach(10, [](int i, int) { if (i == 5) throw RuntimeError("x"); }), RuntimeError);
  pool.ForEach(4, [&](int i, int) { hits[i] = 7; });  // still usable after an error
  EXPECT_EQ(hits[3], 7);
}

TEST(NloptLearner, LocalAndGlobalLearnersFindTheQuadraticOptimum) {
  for (const char* algorithm : {"bobyqa", "subplex", "crs2"}) {
    NloptLearnerOptions o;
    o.algorithm = algorithm;
    o.lower = Eigen::Vector3d::Constant(-5);
    o.upper = Eigen::Vector3d::Constant(5);
    o.max_evaluations = 20000;
    o.xtol_rel = 1e-8;
    const NloptLearnerResult r = RunNloptLearner(Eigen::Vector3d::Zero(), Quadratic, o);
    EXPECT_LT((r.best_theta - kOptimum).cwiseAbs().maxCoeff(), 1e-2) << algorithm << ": " << r.best_theta.transpose();
    EXPECT_EQ(r.evaluations, static_cast<long>(r.history.size()));
  }
}

TEST(NloptLearner, StopsAtTheTargetReward) {
  NloptLearnerOptions o;
  o.lower = Eigen::Vector3d::Constant(-5);
  o.upper = Eigen::Vector3d::Constant(5);
  o.target_reward = -0.1;
  const NloptLearnerResult r = RunNloptLearner(Eigen::Vector3d::Zero(), Quadratic, o);
  ASSERT_GT(r.evaluations_to_target, 0);
  EXPECT_EQ(r.evaluations, r.evaluations_to_target);
  EXPECT_GE(r.best_reward, -0.1);
  EXPECT_THROW(([&] { o.algorithm = "cmaes"; RunNloptLearner(Eigen::Vector3d::Zero(), Quadratic, o); }()), InputError);
}

TEST(NloptLearner, AProblemNloptRefusesIsAnErrorNotAnEmptyResult) {
  // BOBYQA refuses an initial step larger than the box: it used to return no θ at all, and the
  // caller indexed the empty vector.
  NloptLearnerOptions o;
  o.lower = Eigen::Vector3d(0.01, -5, -5);
  o.upper = Eigen::Vector3d(1.0, 5, 5);
  o.initial_step = Eigen::Vector3d(1.0, 0.5, 0.5);
  try {
    RunNloptLearner(Eigen::Vector3d(1.0, 0, 0), Quadratic, o);
    ADD_FAILURE() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("stopped before its first evaluation (invalid arguments)"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("1.000000 in [0.010000, 1.000000]"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace clothmpc::learn
