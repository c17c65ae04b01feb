// The REPS epoch loop (docs/method.md §4.1): draw, roll out in parallel, saturate, weight,
// update, checkpoint.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include <Eigen/Eigenvalues>

#include "checkpoint.h"
#include "clothmpc/common/error.h"
#include "clothmpc/learn/reps.h"
#include "clothmpc/learn/thread_pool.h"

namespace clothmpc::learn {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

// A square root S of a symmetric PSD matrix (S Sᵀ = C); negative round-off eigenvalues are 0.
Eigen::MatrixXd SqrtPsd(const Eigen::MatrixXd& c) {
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(0.5 * (c + c.transpose()));
  return es.eigenvectors() * es.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal();
}

std::string Duration(double s) {
  char buf[32];
  if (!std::isfinite(s) || s < 0) return "?";
  const long t = static_cast<long>(s + 0.5);
  if (t >= 3600) {
    std::snprintf(buf, sizeof(buf), "%ldh%02ldm", t / 3600, (t / 60) % 60);
  } else if (t >= 60) {
    std::snprintf(buf, sizeof(buf), "%ldm%02lds", t / 60, t % 60);
  } else {
    std::snprintf(buf, sizeof(buf), "%lds", t);
  }
  return buf;
}

double Saturate(double r, double min_reward) {
  return (std::isnan(r) || r < min_reward) ? min_reward : r;
}

}  // namespace

Eigen::VectorXd RepsWeightedMean(const Eigen::MatrixXd& thetas, const Eigen::VectorXd& rewards, double epsilon) {
  if (thetas.rows() == 0 || thetas.rows() != rewards.size()) {
    throw InputError("REPS weighted mean: " + std::to_string(thetas.rows()) + " θ rows and " +
                     std::to_string(rewards.size()) + " rewards; expected the same number, at least 1");
  }
  const Eigen::VectorXd d = RepsWeights(rewards, SolveRepsDual(rewards, epsilon));
  return (thetas.transpose() * d) / d.sum();
}

namespace {

// A run that keeps checkpoints resumes the same problem from its last complete epoch: the
// distribution and the samples of that epoch, the summary so far and the best sample.
void StartOrResume(const fs::path& dir, const Eigen::VectorXd& mean0, const Eigen::MatrixXd& cov0, RepsResult& out,
                   Eigen::VectorXd& mean, Eigen::MatrixXd& cov, Eigen::MatrixXd& prev_samples,
                   Eigen::VectorXd& prev_rewards) {
  const int dim = static_cast<int>(mean0.size());
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw RuntimeError(dir.string() + ": cannot create folder: " + ec.message());
  out.resumed_from = checkpoint::LastCompleteEpoch(dir);
  if (out.resumed_from > 0 || fs::exists(checkpoint::DistributionFile(dir, 0))) {
    // Resume only the same problem: the initial distribution must be the one on disk.
    Eigen::VectorXd m0;
    Eigen::MatrixXd c0;
    checkpoint::ReadDistribution(dir, 0, dim, &m0, &c0);
    if (m0 != mean0 || c0 != cov0) {
      throw InputError(checkpoint::DistributionFile(dir, 0).string() +
                       ": the initial distribution on disk differs from this run's; use another folder");
    }
  } else {
    checkpoint::WriteDistribution(dir, 0, mean0, cov0);
  }
  if (out.resumed_from == 0) return;
  checkpoint::ReadDistribution(dir, out.resumed_from, dim, &mean, &cov);
  checkpoint::ReadSamples(dir, out.resumed_from, dim, &prev_samples, &prev_rewards);
  out.epochs = checkpoint::ReadSummary(dir, out.resumed_from);
  for (int e = 1; e <= out.resumed_from; ++e) {
    Eigen::MatrixXd s;
    Eigen::VectorXd r;
    checkpoint::ReadSamples(dir, e, dim, &s, &r);
    Eigen::Index best = 0;
    if (r.maxCoeff(&best) > out.best_reward) {
      out.best_reward = r[best];
      out.best_theta = s.row(best).transpose();
    }
  }
  if (!out.epochs.empty()) out.rollouts = out.epochs.back().rollouts;
}

// One epoch's M samples from N(mean, Σ + λI) (λ = mean(singular values of Σ)/5, UseLambda),
// redrawn where they break the constraints, and their rewards; the whole epoch is drawn again
// while every reward saturates. Returns the number of repeats.
int DrawEpoch(int e, const Eigen::VectorXd& mean, const Eigen::MatrixXd& cov, const RewardFunction& reward,
              const Constraint& feasible, const RepsOptions& o, ThreadPool& pool, Eigen::MatrixXd& samples,
              Eigen::VectorXd& rewards, long& rollouts) {
  const int dim = static_cast<int>(mean.size()), m = o.samples;
  const uint64_t seed_lo = o.seed & 0xffffffffu, seed_hi = o.seed >> 32;
  Eigen::MatrixXd cov_draw = cov;
  if (o.extra_exploration) cov_draw += ExtraExploration(cov) * Eigen::MatrixXd::Identity(dim, dim);
  const Eigen::MatrixXd root = SqrtPsd(cov_draw);
  samples.resize(m, dim);
  rewards.resize(m);
  for (int repeats = 0;; ++repeats) {
    if (repeats > o.max_repeats) {
      throw RuntimeError("REPS epoch " + std::to_string(e) + ": every reward saturated at min_reward = " +
                         std::to_string(o.min_reward) + " in " + std::to_string(repeats) +
                         " draws in a row; widen min_reward or move the initial distribution");
    }
    // The draws depend only on (seed, epoch, repeat): resuming gives the same numbers.
    std::seed_seq seq{seed_lo, seed_hi, static_cast<uint64_t>(e), static_cast<uint64_t>(repeats)};
    std::mt19937_64 rng(seq);
    std::normal_distribution<double> normal(0.0, 1.0);
    for (int i = 0; i < m; ++i) {
      for (int tries = 0;; ++tries) {
        if (tries >= o.max_redraws) {
          throw RuntimeError("REPS epoch " + std::to_string(e) + ": no sample satisfied the constraints in " +
                             std::to_string(o.max_redraws) + " draws; check the bounds against the initial distribution");
        }
        Eigen::VectorXd z(dim);
        for (int j = 0; j < dim; ++j) z[j] = normal(rng);
        const Eigen::VectorXd theta = mean + root * z;
        if (!feasible || feasible(theta)) {
          samples.row(i) = (o.project ? o.project(theta) : theta).transpose();
          break;
        }
      }
    }
    pool.ForEach(m, [&](int i, int worker) {
      rewards[i] = Saturate(reward(samples.row(i).transpose(), worker), o.min_reward);
    });
    rollouts += m;
    if ((rewards.array() > o.min_reward).any()) return repeats;
  }
}

// The REPS update (docs/method.md §4.1) on this epoch's M samples and the previous epoch's M
// (this epoch's twice in the first epoch of a fresh run). Returns η.
double Update(const Eigen::MatrixXd& samples, const Eigen::VectorXd& rewards, const Eigen::MatrixXd& prev_samples,
              const Eigen::VectorXd& prev_rewards, const RepsOptions& o, Eigen::VectorXd& mean, Eigen::MatrixXd& cov) {
  const int m = o.samples, dim = static_cast<int>(mean.size());
  Eigen::MatrixXd all(2 * m, dim);
  Eigen::VectorXd all_rewards(2 * m);
  const bool have_prev = o.reuse_samples && prev_samples.rows() == m;
  all.topRows(m) = samples;
  all.bottomRows(m) = have_prev ? prev_samples : samples;
  all_rewards.head(m) = rewards;
  all_rewards.tail(m) = have_prev ? prev_rewards : rewards;
  if (!o.reuse_samples) {
    all = samples;
    all_rewards = rewards;
  }
  const double eta = SolveRepsDual(all_rewards, o.epsilon, o.eta_min, o.eta_max, o.eta_start);
  WeightedUpdate(all, RepsWeights(all_rewards, eta), &mean, &cov);
  cov = 0.5 * (cov + cov.transpose());
  if (o.project) mean = o.project(mean);
  return eta;
}

void PrintProgress(const RepsOptions& o, const RepsEpoch& ep, const RepsResult& out, double spent_s) {
  const int e = ep.epoch, done = e - out.resumed_from;
  char line[256];
  std::snprintf(line, sizeof(line), "%s epoch %d/%d  best %.5g  mean %.5g  mean-theta %.5g  rollouts %ld  ETA %s",
                o.label.c_str(), e, o.epochs, ep.best_reward, ep.mean_reward, ep.mean_theta_reward,
                out.rollouts, Duration(spent_s / done * (o.epochs - e)).c_str());
  if (o.progress_in_place) {
    *o.progress << "\r" << line << "\033[K" << (e == o.epochs ? "\n" : "") << std::flush;
  } else {
    *o.progress << line << "\n" << std::flush;
  }
}

}  // namespace

RepsResult RunReps(const Eigen::VectorXd& mean0, const Eigen::MatrixXd& cov0,
                   const RewardFunction& reward, const Constraint& feasible,
                   const RepsOptions& o) {
  const int dim = static_cast<int>(mean0.size());
  const int m = o.samples;
  if (dim < 1 || cov0.rows() != dim || cov0.cols() != dim) {
    throw InputError("REPS: mean of " + std::to_string(dim) + " values, covariance " +
                     std::to_string(cov0.rows()) + "x" + std::to_string(cov0.cols()) + "; expected d >= 1 and d x d");
  }
  if (m < 2) throw InputError("REPS: samples = " + std::to_string(m) + "; expected at least 2");
  const fs::path& dir = o.checkpoint_dir;
  const bool keep = !dir.empty();

  RepsResult out;
  Eigen::VectorXd mean = mean0;
  Eigen::MatrixXd cov = cov0;
  Eigen::MatrixXd prev_samples;
  Eigen::VectorXd prev_rewards;
  if (keep) StartOrResume(dir, mean0, cov0, out, mean, cov, prev_samples, prev_rewards);

  ThreadPool pool(o.threads);
  const Clock::time_point session_start = Clock::now();
  for (int e = out.resumed_from + 1; e <= o.epochs; ++e) {
    const Clock::time_point t0 = Clock::now();
    Eigen::MatrixXd samples;
    Eigen::VectorXd rewards;
    RepsEpoch ep;
    ep.epoch = e;
    ep.repeats = DrawEpoch(e, mean, cov, reward, feasible, o, pool, samples, rewards, out.rollouts);
    ep.eta = Update(samples, rewards, prev_samples, prev_rewards, o, mean, cov);
    Eigen::Index best = 0;
    ep.best_reward = rewards.maxCoeff(&best);
    ep.mean_reward = rewards.mean();
    ep.mean_theta_reward = std::numeric_limits<double>::quiet_NaN();
    if (o.evaluate_mean) {
      const double r = reward(mean, 0);
      ep.mean_theta_reward = std::isfinite(r) ? r : std::numeric_limits<double>::quiet_NaN();
      ++out.rollouts;
    }
    ep.rollouts = out.rollouts;
    ep.elapsed_s = std::chrono::duration<double>(Clock::now() - t0).count();
    if (ep.best_reward > out.best_reward) {
      out.best_reward = ep.best_reward;
      out.best_theta = samples.row(best).transpose();
    }
    out.epochs.push_back(ep);
    if (keep) {
      // The distribution file is written last: it marks the epoch complete.
      checkpoint::WriteSamples(dir, e, samples, rewards);
      checkpoint::WriteSummary(dir, out.epochs);
      checkpoint::WriteDistribution(dir, e, mean, cov);
    }
    prev_samples = samples;
    prev_rewards = rewards;
    if (o.progress != nullptr) {
      PrintProgress(o, ep, out, std::chrono::duration<double>(Clock::now() - session_start).count());
    }
  }
  out.mean = mean;
  out.cov = cov;
  return out;
}

}  // namespace clothmpc::learn
