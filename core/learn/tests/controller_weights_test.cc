// The controller-weight structures of docs/method.md §4.3, and REPS with the authors' projection
// (weights divided by their maximum) on a reward that only depends on the ratio r/q.
#include <gtest/gtest.h>

#include <cmath>

#include "clothmpc/common/error.h"
#include "clothmpc/learn/controller_weights.h"
#include "clothmpc/learn/reps.h"

namespace clothmpc::learn {
namespace {

TEST(ControllerWeights, StructuresMapThetaToPerAxisQAndR) {
  AxisWeights w = WeightsFromTheta(WeightStructure::kW1, Eigen::Vector2d(0.5, 0.1));
  EXPECT_EQ(w.q, Eigen::Vector3d::Constant(0.5));
  EXPECT_EQ(w.r, Eigen::Vector3d::Constant(0.1));
  w = WeightsFromTheta(WeightStructure::kW2, Eigen::Vector4d(1.0, 0.7, 0.2, 0.3));
  EXPECT_EQ(w.q, Eigen::Vector3d(1.0, 0.7, 0.2));
  EXPECT_EQ(w.r, Eigen::Vector3d::Constant(0.3));
  // W3: R = Q 10^κ, so R/Q = 10^κ on every axis.
  w = WeightsFromTheta(WeightStructure::kW3, Eigen::Vector4d(1.0, 0.5, 0.25, -0.7));
  EXPECT_EQ(w.q, Eigen::Vector3d(1.0, 0.5, 0.25));
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(w.r[a] / w.q[a], std::pow(10.0, -0.7), 1e-15);
  EXPECT_THROW(WeightsFromTheta(WeightStructure::kW2, Eigen::Vector2d(1, 1)), InputError);
  EXPECT_THROW(ParseWeightStructure("W4"), InputError);
  EXPECT_EQ(std::string(WeightStructureName(ParseWeightStructure("W3"))), "W3");
}

TEST(ControllerWeights, FeasibilityAndNormalisationFollowTheAuthors) {
  // A weight outside [0, 1], or all weights 0, is redrawn; κ is free.
  EXPECT_TRUE(FeasibleWeights(WeightStructure::kW3, Eigen::Vector4d(0.2, 0.0, 1.0, -3.0)));
  EXPECT_FALSE(FeasibleWeights(WeightStructure::kW3, Eigen::Vector4d(0.2, -0.01, 1.0, 0.0)));
  EXPECT_FALSE(FeasibleWeights(WeightStructure::kW1, Eigen::Vector2d(1.01, 0.5)));
  EXPECT_FALSE(FeasibleWeights(WeightStructure::kW1, Eigen::Vector2d(0.0, 0.0)));
  EXPECT_FALSE(FeasibleWeights(WeightStructure::kW1, Eigen::Vector2d(NAN, 0.5)));
  // Divided by the largest weight; κ untouched.
  const Eigen::VectorXd n = NormaliseWeights(WeightStructure::kW3, Eigen::Vector4d(0.2, 0.4, 0.1, -1.5));
  EXPECT_EQ(n, Eigen::Vector4d(0.5, 1.0, 0.25, -1.5));
  Eigen::VectorXd mean, var;
  InitialDistribution(WeightStructure::kW3, &mean, &var);
  EXPECT_EQ(mean, Eigen::Vector4d(0.5, 0.5, 0.5, 0.0));
  EXPECT_EQ(var, Eigen::Vector4d(0.5, 0.5, 0.5, 1.0));
}

TEST(ControllerWeights, RepsWithTheProjectionFindsTheBestRatio) {
  // A stand-in for KPI1 that, like the MPC's cost, depends on r/q only: best at r/q = 0.2.
  const RewardFunction reward = [](const Eigen::VectorXd& th, int) {
    const double ratio = th[1] / th[0];
    return -std::pow(std::log(ratio / 0.2), 2);
  };
  RepsOptions o;
  o.samples = 20;
  o.epochs = 30;
  o.min_reward = -10;
  o.seed = 3;
  o.project = [](const Eigen::VectorXd& th) { return NormaliseWeights(WeightStructure::kW1, th); };
  Eigen::VectorXd mean, var;
  InitialDistribution(WeightStructure::kW1, &mean, &var);
  std::vector<Eigen::VectorXd> seen;
  const RewardFunction recording = [&](const Eigen::VectorXd& th, int w) {
    seen.push_back(th);
    return reward(th, w);
  };
  const RepsResult r = RunReps(NormaliseWeights(WeightStructure::kW1, mean), var.asDiagonal().toDenseMatrix(), recording,
                               [](const Eigen::VectorXd& th) { return FeasibleWeights(WeightStructure::kW1, th); }, o);
  // Every rollout saw a projected sample (max weight 1) and so is the final mean.
  for (const Eigen::VectorXd& th : seen) EXPECT_NEAR(th.maxCoeff(), 1.0, 1e-15) << th.transpose();
  EXPECT_NEAR(r.mean.maxCoeff(), 1.0, 1e-15);
  EXPECT_NEAR(r.mean[1] / r.mean[0], 0.2, 0.02) << r.mean.transpose();
}

}  // namespace
}  // namespace clothmpc::learn
