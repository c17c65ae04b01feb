// Derivative-free learners from NLopt behind the same reward as REPS (docs/learning.md):
// the local LN_BOBYQA and LN_SBPLX (Subplex) and the global GN_CRS2_LM, all on a box.
#ifndef CLOTHMPC_LEARN_NLOPT_LEARNER_H_
#define CLOTHMPC_LEARN_NLOPT_LEARNER_H_

#include <cstdint>
#include <limits>
#include <ostream>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "clothmpc/learn/reps.h"

namespace clothmpc::learn {

struct NloptLearnerOptions {
  std::string algorithm = "bobyqa";  ///< "bobyqa" | "subplex" | "crs2"
  Eigen::VectorXd lower, upper;      ///< the box (required, finite)
  Eigen::VectorXd initial_step;      ///< per-parameter first step (local learners); empty = NLopt's
  long max_evaluations = 2000;
  double xtol_rel = 1e-6;
  /// Stop as soon as a reward >= this is found (the learner comparison); -inf = never.
  double target_reward = -std::numeric_limits<double>::infinity();
  int population = 0;                ///< CRS2 population (0 = NLopt's 10 (d + 1))
  uint64_t seed = 1;                 ///< nlopt_srand (CRS2's random draws)
  double min_reward = -1000;         ///< rewards are saturated below (NaN, -inf) as in REPS
  std::ostream* progress = nullptr;  ///< a line every `progress_every` evaluations
  bool progress_in_place = false;
  long progress_every = 50;
  std::string label;
};

/// One evaluation of the reward (a row of evaluations.csv).
struct Evaluation {
  long index = 0;        ///< 1-based
  double elapsed_s = 0;  ///< since the start of the run
  double reward = 0;     ///< saturated
  double best_reward = 0;  ///< best so far
  Eigen::VectorXd theta;
};

struct NloptLearnerResult {
  Eigen::VectorXd best_theta;
  double best_reward = -std::numeric_limits<double>::infinity();
  std::vector<Evaluation> history;
  long evaluations = 0;
  /// First evaluation whose reward reached target_reward (0 = never) and its wall time.
  long evaluations_to_target = 0;
  double seconds_to_target = 0;
  double wall_s = 0;
  std::string stop_reason;  ///< NLopt's result, in words
};

/// Maximises `reward` from x0 on [lower, upper] (serially: worker 0).
/// @throws InputError for an unknown algorithm or a bad box (the message names the value).
NloptLearnerResult RunNloptLearner(const Eigen::VectorXd& x0, const RewardFunction& reward,
                                   const NloptLearnerOptions& options);

/// Writes evaluations.csv (index, elapsed_s, reward, best_reward, theta_0..) atomically.
void WriteEvaluations(const std::filesystem::path& file, const std::vector<Evaluation>& history);

}  // namespace clothmpc::learn

#endif  // CLOTHMPC_LEARN_NLOPT_LEARNER_H_
