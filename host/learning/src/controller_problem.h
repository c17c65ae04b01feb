// The controller learning's pieces (host/learning/src/controller_*.cc): the problem read from a
// controller-learning config and one learning run of it.
#ifndef CLOTHMPC_LEARNING_CONTROLLER_PROBLEM_H_
#define CLOTHMPC_LEARNING_CONTROLLER_PROBLEM_H_

#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "clothmpc/config/config.h"
#include "clothmpc/learn/controller_weights.h"

namespace clothmpc::learning::tuning {

namespace fs = std::filesystem;
using nlohmann::json;
using learn::WeightStructure;

struct CtrlProblem {
  config::Document doc;
  fs::path config_path, experiment;
  std::vector<std::string> sets;  ///< the experiment overrides, as --set arguments
  WeightStructure structure = WeightStructure::kW1;
  bool reward_time = false, adaptive = false, du = true, greedy = false;
  double ts_s = 0;
  int horizon = 0, trajectory = 0;
  Eigen::VectorXd mean0, variance0;
  fs::path out;
};


/// A weight vector as a JSON array [x, y, z] (result.json, the --all report).
inline json AxisJson(const Eigen::Vector3d& v) { return json::array({v[0], v[1], v[2]}); }

/// The weights of θ and the structure flags as --set arguments of `clothmpc run`.
std::vector<std::string> WeightSets(const CtrlProblem& p, const Eigen::VectorXd& theta);

/// Reads and checks a controller-learning config with the --set overrides `sets`.
/// @throws InputError for the first bad value (nothing is written before).
CtrlProblem LoadCtrlProblem(const fs::path& config_path, const std::vector<std::string>& sets, const std::string& out_flag);

/// One learning run: learn, re-simulate the result (final_run/), write config.learned.json and
/// result.json; returns result.json's content.
json LearnOne(const CtrlProblem& p, int threads, bool quiet);

}  // namespace clothmpc::learning::tuning

#endif  // CLOTHMPC_LEARNING_CONTROLLER_PROBLEM_H_
