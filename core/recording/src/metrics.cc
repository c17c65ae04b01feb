#include "clothmpc/recording/metrics.h"

#include <cmath>

namespace clothmpc::recording {

// These run once per replay, thousands of times in a learning run or a diagnosis, on 3N x T
// matrices: they read the two matrices in place (no 3N x T difference is formed) and sum each
// row over the frames in frame order, so every figure is the same to the last bit as the
// row-wise expressions they replace.

double RowWeightedReward(const Eigen::MatrixXd& real, const Eigen::MatrixXd& model,
                         const mesh::Grid& grid) {
  const int n = grid.num_nodes();
  const Eigen::Index frames = real.cols();
  double reward = 0.0;
  Eigen::ArrayXd e(frames);  // one row's scaled error, reused
  for (int k = 0; k < n; ++k) {
    const int row = k / grid.n_cols;
    const double w = static_cast<double>(grid.n_rows - row) / grid.n_rows;  // docs/method.md §4.2
    for (int a = 0; a < 3; ++a) {
      e = 100.0 * (real.row(a * n + k) - model.row(a * n + k)).array();
      reward -= w * w * e.square().sum() / static_cast<double>(frames);
    }
  }
  return reward;
}

Eigen::VectorXd RowSquaredErrorSums(const Eigen::MatrixXd& real, const Eigen::MatrixXd& model) {
  const Eigen::Index rows = real.rows(), frames = real.cols();
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(rows);
  for (Eigen::Index t = 0; t < frames; ++t) {
    const double* r = real.data() + t * rows;
    const double* m = model.data() + t * rows;
    for (Eigen::Index i = 0; i < rows; ++i) {
      const double d = r[i] - m[i];
      sum[i] += d * d;
    }
  }
  return sum;
}

namespace {

// Σ_t |p_real - p_model|² of node k, in the order of the row sums.
double NodeSquaredSum(const Eigen::MatrixXd& real, const Eigen::MatrixXd& model, int n, int k) {
  double axis[3] = {0, 0, 0};
  const Eigen::Index rows = real.rows();
  for (Eigen::Index t = 0; t < real.cols(); ++t) {
    for (int a = 0; a < 3; ++a) {
      const double d = real.data()[t * rows + a * n + k] - model.data()[t * rows + a * n + k];
      axis[a] += d * d;
    }
  }
  return axis[0] + axis[1] + axis[2];
}

}  // namespace

Eigen::VectorXd NodeRmse(const Eigen::MatrixXd& real, const Eigen::MatrixXd& model, int n) {
  const Eigen::VectorXd sum = RowSquaredErrorSums(real, model);
  Eigen::VectorXd out(n);
  for (int k = 0; k < n; ++k) {
    const double sq = sum[k] + sum[n + k] + sum[2 * n + k];
    out[k] = std::sqrt(sq / static_cast<double>(real.cols()));
  }
  return out;
}

double LowerCornerRmse(const Eigen::MatrixXd& real, const Eigen::MatrixXd& model,
                       const mesh::Grid& grid) {
  const int n = grid.num_nodes();
  const double frames = static_cast<double>(real.cols());
  const double l = std::sqrt(NodeSquaredSum(real, model, n, grid.lower_left()) / frames);
  const double r = std::sqrt(NodeSquaredSum(real, model, n, grid.lower_right()) / frames);
  return std::sqrt(0.5 * (l * l + r * r));
}

}  // namespace clothmpc::recording
