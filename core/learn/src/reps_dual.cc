// The REPS dual and the weighted update (docs/method.md §4.1).
#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/SVD>
#include <nlopt.h>

#include "clothmpc/common/error.h"
#include "clothmpc/learn/reps.h"

namespace clothmpc::learn {

double RepsDual(const Eigen::VectorXd& rewards, double eta, double epsilon, double* grad) {
  const double r_max = rewards.maxCoeff();
  // w_i = exp((R_i − R_max)/η) ∈ (0, 1], the largest is 1: no overflow for any η > 0.
  const Eigen::ArrayXd a = (rewards.array() - r_max) / eta;
  const Eigen::ArrayXd w = a.exp();
  const double sum_w = w.sum();
  const double m = static_cast<double>(rewards.size());
  const double log_mean = std::log(sum_w / m);
  if (grad != nullptr) {
    // dg/dη = ε + log((1/M) Σ w) − Σ w_i (R_i − R_max) / (η Σ w)
    *grad = epsilon + log_mean - (w * a).sum() / sum_w;
  }
  return eta * epsilon + eta * log_mean + r_max;
}

namespace {

struct DualData {
  const Eigen::VectorXd* rewards;
  double epsilon;
};

double DualObjective(unsigned n, const double* x, double* grad, void* data) {
  const auto* d = static_cast<const DualData*>(data);
  double g = 0;
  const double value = RepsDual(*d->rewards, x[0], d->epsilon, grad != nullptr ? &g : nullptr);
  if (grad != nullptr) grad[0] = g;
  return value;
}

}  // namespace

double SolveRepsDual(const Eigen::VectorXd& rewards, double epsilon, double eta_min,
                     double eta_max, double eta_start) {
  if (rewards.size() == 0) throw RuntimeError("REPS dual: no rewards");
  // The dual is convex in η (a perspective of log-sum-exp); the authors minimised it with
  // fmincon's active-set method on [5e-4, 100] from 0.01. Here NLopt's MMA with the exact
  // derivative on the same box and start.
  DualData data{&rewards, epsilon};
  nlopt_opt opt = nlopt_create(NLOPT_LD_MMA, 1);
  nlopt_set_lower_bounds1(opt, eta_min);
  nlopt_set_upper_bounds1(opt, eta_max);
  nlopt_set_min_objective(opt, &DualObjective, &data);
  nlopt_set_xtol_rel(opt, 1e-12);
  nlopt_set_ftol_rel(opt, 1e-15);
  nlopt_set_maxeval(opt, 2000);
  double eta = std::clamp(eta_start, eta_min, eta_max);
  double value = 0;
  const nlopt_result status = nlopt_optimize(opt, &eta, &value);
  nlopt_destroy(opt);
  if (status < 0 || !std::isfinite(eta)) {
    throw RuntimeError("REPS dual: NLopt failed (status " + std::to_string(static_cast<int>(status)) + ")");
  }
  return std::clamp(eta, eta_min, eta_max);
}

Eigen::VectorXd RepsWeights(const Eigen::VectorXd& rewards, double eta) {
  return ((rewards.array() - rewards.maxCoeff()) / eta).exp().matrix();
}

void WeightedUpdate(const Eigen::MatrixXd& samples, const Eigen::VectorXd& weights,
                    Eigen::VectorXd* mean, Eigen::MatrixXd* cov) {
  const double sum_d = weights.sum();
  *mean = samples.transpose() * weights / sum_d;
  const Eigen::MatrixXd centred = samples.rowwise() - mean->transpose();
  // Z = ((Σd)² − Σd²)/Σd: the unbiased weighted covariance (the authors' +1e−9 guards Z = 0,
  // a single dominant sample).
  const double z = (sum_d * sum_d - weights.squaredNorm()) / sum_d;
  *cov = centred.transpose() * weights.asDiagonal() * centred / (z + 1e-9);
}

double ExtraExploration(const Eigen::MatrixXd& cov) {
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(cov);
  return svd.singularValues().mean() / 5.0;
}

}  // namespace clothmpc::learn
