#include "clothmpc/learn/controller_weights.h"

#include <cmath>

#include "clothmpc/common/error.h"

namespace clothmpc::learn {

WeightStructure ParseWeightStructure(const std::string& name) {
  if (name == "W1") return WeightStructure::kW1;
  if (name == "W2") return WeightStructure::kW2;
  if (name == "W3") return WeightStructure::kW3;
  throw InputError("weight structure \"" + name + "\": expected W1, W2 or W3");
}

const char* WeightStructureName(WeightStructure s) {
  switch (s) {
    case WeightStructure::kW1: return "W1";
    case WeightStructure::kW2: return "W2";
    case WeightStructure::kW3: return "W3";
  }
  return "?";
}

std::vector<std::string> WeightParamNames(WeightStructure s) {
  switch (s) {
    case WeightStructure::kW1: return {"q", "r"};
    case WeightStructure::kW2: return {"qx", "qy", "qz", "r"};
    case WeightStructure::kW3: return {"qx", "qy", "qz", "kappa"};
  }
  return {};
}

std::vector<bool> WeightMask(WeightStructure s) {
  switch (s) {
    case WeightStructure::kW1: return {true, true};
    case WeightStructure::kW2: return {true, true, true, true};
    case WeightStructure::kW3: return {true, true, true, false};
  }
  return {};
}

void InitialDistribution(WeightStructure s, Eigen::VectorXd* mean, Eigen::VectorXd* variance) {
  const std::vector<bool> mask = WeightMask(s);
  const Eigen::Index d = static_cast<Eigen::Index>(mask.size());
  mean->resize(d);
  variance->resize(d);
  for (Eigen::Index i = 0; i < d; ++i) {
    (*mean)[i] = mask[static_cast<size_t>(i)] ? 0.5 : 0.0;
    (*variance)[i] = mask[static_cast<size_t>(i)] ? 0.5 : 1.0;
  }
}

namespace {

void CheckSize(WeightStructure s, const Eigen::VectorXd& theta) {
  const size_t d = WeightMask(s).size();
  if (static_cast<size_t>(theta.size()) != d) {
    throw InputError(std::string("θ of ") + WeightStructureName(s) + " has " + std::to_string(d) +
                     " entries, got " + std::to_string(theta.size()));
  }
}

}  // namespace

bool FeasibleWeights(WeightStructure s, const Eigen::VectorXd& theta) {
  CheckSize(s, theta);
  const std::vector<bool> mask = WeightMask(s);
  bool any_positive = false;
  for (Eigen::Index i = 0; i < theta.size(); ++i) {
    if (!std::isfinite(theta[i])) return false;
    if (!mask[static_cast<size_t>(i)]) continue;
    if (theta[i] < 0 || theta[i] > 1) return false;
    any_positive = any_positive || theta[i] > 0;
  }
  return any_positive;
}

Eigen::VectorXd NormaliseWeights(WeightStructure s, const Eigen::VectorXd& theta) {
  CheckSize(s, theta);
  const std::vector<bool> mask = WeightMask(s);
  double max = 0;
  for (Eigen::Index i = 0; i < theta.size(); ++i) {
    if (mask[static_cast<size_t>(i)]) max = std::max(max, theta[i]);
  }
  Eigen::VectorXd out = theta;
  if (!(max > 0)) return out;
  for (Eigen::Index i = 0; i < theta.size(); ++i) {
    if (mask[static_cast<size_t>(i)]) out[i] /= max;
  }
  return out;
}

AxisWeights WeightsFromTheta(WeightStructure s, const Eigen::VectorXd& theta) {
  CheckSize(s, theta);
  AxisWeights w;
  switch (s) {
    case WeightStructure::kW1:
      w.q.setConstant(theta[0]);
      w.r.setConstant(theta[1]);
      break;
    case WeightStructure::kW2:
      w.q = theta.head<3>();
      w.r.setConstant(theta[3]);
      break;
    case WeightStructure::kW3:
      w.q = theta.head<3>();
      w.r = w.q * std::pow(10.0, theta[3]);
      break;
  }
  return w;
}

}  // namespace clothmpc::learn
