#include "clothmpc/recording/metrics.h"

namespace clothmpc::recording {

double RowWeightedReward(const Eigen::MatrixXd& real, const Eigen::MatrixXd& model,
                         const mesh::Grid& grid) {
  const int n = grid.num_nodes();
  const Eigen::Index frames = real.cols();
  double reward = 0.0;
  for (int k = 0; k < n; ++k) {
    const int row = k / grid.n_cols;
    const double w = static_cast<double>(grid.n_rows - row) / grid.n_rows;  // docs/method.md §4.2
    for (int a = 0; a < 3; ++a) {
      const Eigen::ArrayXd e = 100.0 * (real.row(a * n + k) - model.row(a * n + k)).array();
      reward -= w * w * e.square().sum() / static_cast<double>(frames);
    }
  }
  return reward;
}

Eigen::VectorXd NodeRmse(const Eigen::MatrixXd& real, const Eigen::MatrixXd& model, int n) {
  Eigen::VectorXd out(n);
  const Eigen::MatrixXd d = real - model;
  for (int k = 0; k < n; ++k) {
    const double sq = d.row(k).squaredNorm() + d.row(n + k).squaredNorm() + d.row(2 * n + k).squaredNorm();
    out[k] = std::sqrt(sq / static_cast<double>(real.cols()));
  }
  return out;
}

double LowerCornerRmse(const Eigen::MatrixXd& real, const Eigen::MatrixXd& model,
                       const mesh::Grid& grid) {
  const Eigen::VectorXd node = NodeRmse(real, model, grid.num_nodes());
  const double l = node[grid.lower_left()], r = node[grid.lower_right()];
  return std::sqrt(0.5 * (l * l + r * r));
}

}  // namespace clothmpc::recording
