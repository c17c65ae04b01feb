// The model learning's pieces (host/learning/src/model_*.cc): the problem read from a learning
// config, the rollouts that score a θ, and the learners' outcome.
#ifndef CLOTHMPC_LEARNING_MODEL_PROBLEM_H_
#define CLOTHMPC_LEARNING_MODEL_PROBLEM_H_

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <nlohmann/json.hpp>

#include "clothmpc/common/error.h"
#include "clothmpc/learn/thread_pool.h"
#include "clothmpc/loader/components.h"
#include "clothmpc/recording/recording.h"
#include "clothmpc/runner/experiment.h"
#include "clothmpc/runner/horizon.h"
#include "clothmpc/runner/replay.h"

namespace clothmpc::learning::identification {

namespace fs = std::filesystem;
using nlohmann::json;

// Everything a learning run needs, checked before anything is written.
struct Problem {
  runner::ValidatedConfig cfg;
  fs::path config_path;
  int n = 0;
  double ts_s = 0;
  uint64_t seed = 0;
  json model_entry;  ///< /model, with the learning run's n as its size
  std::vector<std::string> recording_names;
  std::vector<recording::Recording> recordings;  ///< on the n x n grid, step ts_s
  std::vector<std::string> param_names;
  Eigen::VectorXd scale;                    ///< every parameter of the model
  Eigen::VectorXd full_mean0;               ///< every parameter (normalised): the fixed ones' values
  std::vector<Eigen::Index> free;           ///< the learned parameters' indices
  Eigen::VectorXd mean0, variance0, lower, upper;  ///< of the free parameters only
  std::vector<std::string> validation_names;
  std::vector<recording::Recording> validation;
  fs::path out;
  std::vector<std::string> sets;   ///< the --set of the command (for the fitted config's provenance)
  bool horizon_objective = false;
  runner::HorizonOptions horizon;  ///< the objective's, and the validation's horizon scores
};

/// Reads and checks the learning config `config_path` with the --set overrides `sets`; the
/// learning folder is `out_flag`, else /output_dir, else runs/learn_<config name>.
/// @throws InputError for the first bad value (nothing is written before).
Problem LoadProblem(const fs::path& config_path, const std::vector<std::string>& sets, const std::string& out_flag);

/// A recording's name in the tables: its folder's name, or the pack file's recording name.
std::string RecordingName(const fs::path& path);

// ---------------------------------------------------------------------------------------------
// The reward: the mean over the recordings of the authors' row-weighted reward (§4.2).
// ---------------------------------------------------------------------------------------------

// The bound of the horizon objective's stability guard (see Rollouts::Reward).
inline constexpr double kStableOpenLoopRmseM = 1.0;

// max |λ(A)| of a linear model at its last reset (the grasped rows' eigenvalue 1 included).
inline double SpectralRadius(const loader::ModelComponent& model) {
  const Eigen::MatrixXd A = model.GetLinear().A;
  return A.eigenvalues().cwiseAbs().maxCoeff();
}

class Rollouts {
 public:
  /// One model per worker (REPS scores `workers` samples at once). A sequential learner (BOBYQA
  /// and the other NLopt learners: one θ at a time) passes `recording_threads` > 1 instead:
  /// worker 0's rollout then replays its recordings in parallel, one model per thread; each
  /// recording's replay is independent, so every figure is the same as one after the other.
  Rollouts(const Problem& p, int workers, int recording_threads = 1) : p_(p) {
    const int models = std::max(workers, recording_threads);
    for (int w = 0; w < models; ++w) models_.push_back(runner::CreateModel(p.cfg, "/model", p.ts_s, p.model_entry, p.seed));
    if (recording_threads > 1) pool_ = std::make_unique<learn::ThreadPool>(recording_threads);
  }
  /// Every parameter, physical, from the free ones (normalised).
  Eigen::VectorXd Physical(const Eigen::VectorXd& free_norm) const {
    Eigen::VectorXd full = p_.full_mean0;
    for (size_t j = 0; j < p_.free.size(); ++j) full[p_.free[j]] = free_norm[static_cast<Eigen::Index>(j)];
    return full.cwiseProduct(p_.scale);
  }

  /// Per-recording rewards (NaN when the model refuses θ or diverges).
  std::vector<runner::ReplayResult> Replays(const Eigen::VectorXd& free_norm, int worker,
                                            const std::vector<recording::Recording>* recordings = nullptr) {
    return OnEach<runner::ReplayResult>(free_norm, worker, recordings, [](loader::ModelComponent& m, const recording::Recording& r) {
      return runner::Replay(m, r);
    });
  }

  /// The horizon prediction of every recording (default the training ones).
  std::vector<runner::HorizonResult> Horizons(const Eigen::VectorXd& free_norm, int worker,
                                              const std::vector<recording::Recording>* recordings = nullptr) {
    return OnEach<runner::HorizonResult>(free_norm, worker, recordings, [this](loader::ModelComponent& m, const recording::Recording& r) {
      return runner::HorizonReplay(m, r, p_.horizon);
    });
  }

  double Reward(const Eigen::VectorXd& theta_norm, int worker) {
    try {
      if (p_.horizon_objective) {
        // A model good for half a second can still be unstable (a linear COM with a growing
        // mode predicts 0.5 s well and diverges over a recording, and so would an MPC's
        // prediction from a state it did not see): θ must also keep the open-loop replay of
        // every training recording bounded (lower-corner RMSE <= 1 m) and, for a linear model,
        // x+ = A x + ... must not grow (spectral radius of A <= 1), else the worst reward.
        for (const runner::ReplayResult& r : Replays(theta_norm, worker)) {
          if (!(r.lower_corner_rmse_m <= kStableOpenLoopRmseM)) return -std::numeric_limits<double>::infinity();
        }
        loader::ModelComponent& model = *models_[static_cast<size_t>(worker)];
        if (model.is_linear() && SpectralRadius(model) > 1 + 1e-9) return -std::numeric_limits<double>::infinity();
        // Minus the mean square error at the horizon [cm^2]: a reward on the authors' scale.
        double sum = 0;
        for (const runner::HorizonResult& h : Horizons(theta_norm, worker)) sum += 1e4 * h.model.at_horizon_m * h.model.at_horizon_m;
        const double mean = -sum / static_cast<double>(p_.recordings.size());
        return std::isfinite(mean) ? mean : -std::numeric_limits<double>::infinity();
      }
      double sum = 0;
      for (const runner::ReplayResult& r : Replays(theta_norm, worker)) sum += r.reward;
      const double mean = sum / static_cast<double>(p_.recordings.size());
      return std::isfinite(mean) ? mean : -std::numeric_limits<double>::infinity();
    } catch (const RuntimeError&) {
      // The plug-in refused θ (e.g. a positive stiffness) or the rollout failed: the worst
      // reward, as the authors' NaN -> -inf.
      return -std::numeric_limits<double>::infinity();
    }
  }

 private:
  // `job` on every recording with θ set, on worker's model, or on the pool's models.
  template <typename Result, typename Job>
  std::vector<Result> OnEach(const Eigen::VectorXd& free_norm, int worker, const std::vector<recording::Recording>* recordings,
                             const Job& job) {
    const std::vector<recording::Recording>& recs = recordings ? *recordings : p_.recordings;
    const Eigen::VectorXd theta = Physical(free_norm);
    if (!pool_ || worker != 0 || recs.size() < 2) {
      loader::ModelComponent& model = *models_[static_cast<size_t>(worker)];
      model.SetParams(theta);
      std::vector<Result> out;
      for (const recording::Recording& r : recs) out.push_back(job(model, r));
      return out;
    }
    // Every model gets θ first: the caller may read models_[0] afterwards (its spectral radius).
    for (int w = 0; w < pool_->num_workers(); ++w) models_[static_cast<size_t>(w)]->SetParams(theta);
    std::vector<Result> out(recs.size());
    pool_->ForEach(static_cast<int>(recs.size()), [&](int i, int w) {
      out[static_cast<size_t>(i)] = job(*models_[static_cast<size_t>(w)], recs[static_cast<size_t>(i)]);
    });
    return out;
  }

  const Problem& p_;
  std::vector<std::unique_ptr<loader::ModelComponent>> models_;
  std::unique_ptr<learn::ThreadPool> pool_;  // only for a sequential learner with -j > 1
};

struct Outcome {
  Eigen::VectorXd theta;  ///< physical
  double reward = 0;
  long rollouts = 0;
  double wall_s = 0;
};

/// One learning run of `p` (REPS or an NLopt learner), resumable, with its files written.
Outcome Learn(const Problem& p, int threads, bool quiet);

/// The authors' procedure: one run per recording, then the REPS-weighted mean of the θ.
Outcome LearnPerRecording(const Problem& p, int threads, bool quiet);

}  // namespace clothmpc::learning::identification

#endif  // CLOTHMPC_LEARNING_MODEL_PROBLEM_H_
