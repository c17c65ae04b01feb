// Open-loop comparison of a model run against a recording (docs/method.md §4.2).
#ifndef CLOTHMPC_RECORDING_METRICS_H_
#define CLOTHMPC_RECORDING_METRICS_H_

#include <Eigen/Core>

#include "clothmpc/mesh/mesh.h"

namespace clothmpc::recording {

/// The authors' learning reward: -Σ_{k,a} w_k² mean_t [100 (p_real - p_model)]² (cm², positions
/// of every node and axis, all frames), with row weights w_k = (n_rows - row(k))/n_rows so the
/// bottom row weighs 1 and the top row 1/n. Columns are frames (3N x T each).
double RowWeightedReward(const Eigen::MatrixXd& real, const Eigen::MatrixXd& model,
                         const mesh::Grid& grid);

/// Σ_t (real - model)² of every row (3N), summed in frame order.
Eigen::VectorXd RowSquaredErrorSums(const Eigen::MatrixXd& real, const Eigen::MatrixXd& model);

/// Per-node RMSE [m] over time of the 3D distance, N entries.
Eigen::VectorXd NodeRmse(const Eigen::MatrixXd& real, const Eigen::MatrixXd& model, int num_nodes);

/// RMSE [m] over every frame and both lower corners of the 3D distance.
double LowerCornerRmse(const Eigen::MatrixXd& real, const Eigen::MatrixXd& model,
                       const mesh::Grid& grid);

}  // namespace clothmpc::recording

#endif  // CLOTHMPC_RECORDING_METRICS_H_
