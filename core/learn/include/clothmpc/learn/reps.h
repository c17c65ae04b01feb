// Episodic REPS as the authors ran it (docs/method.md §4.1; Peters et al. 2010): a Gaussian
// search distribution over a parameter vector, a KL bound ε on each update, the dual solved
// with NLopt, sample reuse of the previous epoch, extra exploration λ, reward saturation and
// redraw of samples that break the constraints. Generic: any parameter vector, any reward.
#ifndef CLOTHMPC_LEARN_REPS_H_
#define CLOTHMPC_LEARN_REPS_H_

#include <cstdint>
#include <filesystem>
#include <functional>
#include <limits>
#include <ostream>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace clothmpc::learn {

/// Reward of one parameter vector (larger is better; NaN counts as -inf). `worker` in
/// [0, threads) names the calling thread, so the caller can keep one model per thread.
/// Called concurrently from different workers.
using RewardFunction = std::function<double(const Eigen::VectorXd& theta, int worker)>;
/// True when a sample satisfies the constraints; a sample that does not is redrawn.
using Constraint = std::function<bool(const Eigen::VectorXd& theta)>;
/// Maps a feasible sample onto the set the reward is defined on (e.g. controller weights
/// divided by their maximum, docs/method.md §4.3). Applied to every sample before its rollout
/// and to μ after every update; the update sees the projected samples.
using Projection = std::function<Eigen::VectorXd(const Eigen::VectorXd& theta)>;

struct RepsOptions {
  int samples = 50;             ///< M, rollouts per epoch (docs/method.md §4.2: 50)
  int epochs = 20;              ///< epochs in total (a resumed run continues up to this)
  double epsilon = 0.5;         ///< KL bound ε of the dual
  double min_reward = -1000;    ///< rewards are saturated below at minRwd
  bool extra_exploration = true;  ///< sample from Σ + λI, λ = mean(singular values of Σ)/5
  bool reuse_samples = true;    ///< update with this epoch's and the previous epoch's samples
  double eta_min = 5e-4, eta_max = 100, eta_start = 0.01;  ///< η box and start of the dual
  int max_redraws = 100000;     ///< per sample, before the run fails
  int max_repeats = 50;         ///< all-saturated epochs in a row, before the run fails
  uint64_t seed = 1;            ///< the draws of epoch e, try r come from seed_seq{seed, e, r}
  int threads = 1;              ///< rollouts in parallel
  /// Where every epoch is written (epoch_NNNN_samples.csv, epoch_NNNN_distribution.csv,
  /// epochs.csv) and resumed from; empty = keep nothing on disk.
  std::filesystem::path checkpoint_dir;
  /// Also roll out the updated mean once per epoch (the authors' RWMW), reported per epoch.
  bool evaluate_mean = true;
  std::ostream* progress = nullptr;  ///< one line per epoch (epoch, best, mean, ETA); null = quiet
  bool progress_in_place = false;    ///< rewrite the line with '\r' (a terminal)
  std::string label = "reps";        ///< first word of the progress line
  Projection project;                ///< null = the identity
};

/// What one epoch did (also a row of epochs.csv).
struct RepsEpoch {
  int epoch = 0;          ///< 1-based
  int repeats = 0;        ///< all-saturated draws repeated before this one
  double eta = 0;         ///< the dual's minimiser
  double best_reward = 0;  ///< best (saturated) reward among this epoch's samples
  double mean_reward = 0;  ///< mean (saturated) reward of this epoch's samples
  double mean_theta_reward = 0;  ///< reward of the updated mean (NaN if not evaluated)
  long rollouts = 0;      ///< rollouts so far, the mean evaluations included
  double elapsed_s = 0;   ///< wall time of this epoch
};

struct RepsResult {
  Eigen::VectorXd mean;  ///< μ after the last epoch
  Eigen::MatrixXd cov;   ///< Σ after the last epoch
  Eigen::VectorXd best_theta;  ///< best sample over all epochs
  double best_reward = -std::numeric_limits<double>::infinity();
  std::vector<RepsEpoch> epochs;
  int resumed_from = 0;  ///< last epoch found on disk (0 = fresh run)
  long rollouts = 0;
};

/// The dual of the episodic REPS step (docs/method.md §4.1):
/// g(η) = η ε + η log((1/M) Σ_i exp((R_i − R_max)/η)) + R_max; its derivative into `grad`.
double RepsDual(const Eigen::VectorXd& rewards, double eta, double epsilon, double* grad = nullptr);

/// Minimises the dual over η ∈ [eta_min, eta_max] from eta_start with NLopt (MMA with the
/// analytic derivative, then a bounded polish); returns η.
double SolveRepsDual(const Eigen::VectorXd& rewards, double epsilon, double eta_min = 5e-4,
                     double eta_max = 100, double eta_start = 0.01);

/// The weights d_i = exp((R_i − R_max)/η).
Eigen::VectorXd RepsWeights(const Eigen::VectorXd& rewards, double eta);

/// The weighted update: μ = Σ d_i θ_i / Σ d_i, Σ = Σ d_i (θ_i − μ)(θ_i − μ)ᵀ / (Z + 1e−9),
/// Z = ((Σd)² − Σd²)/Σd. `samples` rows are θ_i.
void WeightedUpdate(const Eigen::MatrixXd& samples, const Eigen::VectorXd& weights,
                    Eigen::VectorXd* mean, Eigen::MatrixXd* cov);

/// The authors' LUT construction (docs/method.md §4.2, `analyze_model_results.m`): the mean of
/// independently learned θ (rows of `thetas`) weighted by the REPS weights of their final
/// rewards, η from the dual with bound ε. Rewards are used as given (clip them first).
/// @throws InputError for no rows or a size mismatch.
Eigen::VectorXd RepsWeightedMean(const Eigen::MatrixXd& thetas, const Eigen::VectorXd& rewards, double epsilon = 0.5);

/// λ = mean(singular values of Σ)/5 (the authors' UseLambda).
double ExtraExploration(const Eigen::MatrixXd& cov);

/// Runs REPS from N(mean0, cov0). With a checkpoint_dir holding epochs of an earlier run of
/// the same problem, continues after its last complete epoch (the result is the same as an
/// uninterrupted run: every epoch's draws depend only on the seed and the epoch).
/// @throws RuntimeError when no feasible sample is found in max_redraws tries, when
///         max_repeats epochs in a row are all saturated, or a checkpoint cannot be written.
/// @throws InputError when the checkpoint folder holds epochs of another dimension.
RepsResult RunReps(const Eigen::VectorXd& mean0, const Eigen::MatrixXd& cov0,
                   const RewardFunction& reward, const Constraint& feasible,
                   const RepsOptions& options);

}  // namespace clothmpc::learn

#endif  // CLOTHMPC_LEARN_REPS_H_
