// Open-loop replay of a model against a recording (the authors' sim_ol_theta_realcloth,
// method-notes §4.2): the model starts at frame 0 with zero velocity and is driven by the
// recorded upper corners, one step per sample.
#ifndef CLOTHMPC_RUNNER_REPLAY_H_
#define CLOTHMPC_RUNNER_REPLAY_H_

#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "clothmpc/loader/components.h"
#include "clothmpc/recording/recording.h"

namespace clothmpc::runner {

struct ReplayResult {
  mesh::Grid grid;                 ///< the model's mesh (the recording is brought to it)
  std::vector<double> t_s;
  Eigen::MatrixXd real, model;     ///< 3N x T positions
  double reward = 0;               ///< the authors' row-weighted reward [cm²]
  double lower_corner_rmse_m = 0;
  Eigen::VectorXd node_rmse_m;     ///< N
  std::vector<double> lower_corner_error_m;  ///< per frame, mean of the two corners' 3D errors
};

/// Replays `model` (already created with the recording's step as its Ts) on `rec`.
ReplayResult Replay(loader::ModelComponent& model, const recording::Recording& rec);

/// Writes replay.json (the totals: reward, lower-corner and mesh RMSE, per-node RMSE),
/// replay.csv (per frame: t, real and model lower corners, their error) and node_error.csv
/// (per frame, the 3D error of every node) atomically into `dir`.
void WriteReplay(const std::filesystem::path& dir, const ReplayResult& r, const nlohmann::json& about);

}  // namespace clothmpc::runner

#endif  // CLOTHMPC_RUNNER_REPLAY_H_
