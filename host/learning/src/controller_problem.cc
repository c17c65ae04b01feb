// The controller learning's problem (controller_problem.h): a controller-learning config
// (configs/paper/learn_ctrl/*.json) validated, and the weights of a θ as --set arguments.
#include "controller_problem.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "clothmpc/common/error.h"
#include "clothmpc/config/config.h"
#include "clothmpc/config/schema.h"
#include "clothmpc/learn/controller_weights.h"
#include "clothmpc/runner/experiment.h"
#include "util.h"

namespace clothmpc::learning::tuning {
namespace {

const json& LearnControllerSchema() {
  static const json schema = json::parse(R"json({
  "type": "object", "required": ["experiment", "structure", "reward", "q", "penalty"],
  "properties": {
    "description": {"type": "string", "default": "", "description": "free text"},
    "experiment": {"type": "string", "description": "the closed-loop run config (relative to this file) every rollout runs"},
    "set": {"type": "object", "default": {}, "additionalProperties": true, "description": "overrides on the experiment, {\"/json/pointer\": value}"},
    "structure": {"enum": ["W1", "W2", "W3"], "description": "W1 [q, r], W2 [qx, qy, qz, r], W3 [qx, qy, qz, κ] with R = Q 10^κ"},
    "reward": {"enum": ["RwdE", "RwdET"], "description": "−KPI1 [mm], or −(KPI1 + TOV) with TOV = max(τ̄/Ts − 1, 0)"},
    "q": {"enum": ["constant", "adaptive"], "description": "constant Q (Qk) or the adaptive Q_a (Qa, /controller/adaptive_q = joint)"},
    "penalty": {"enum": ["du", "u"], "description": "penalise Δu (Du) or u"},
    "learner": {"enum": ["reps", "greedy"], "default": "reps",
      "description": "reps (Exps3) or the greedy search of the lowest stable r at q = 1 (Exps5, W1 only)"},
    "reps": {"type": "object", "default": {}, "properties": {
      "epsilon": {"type": "number", "exclusiveMinimum": 0, "default": 0.5},
      "min_reward": {"type": "number", "default": -10, "description": "minRwd of the controller learning"},
      "extra_exploration": {"type": "boolean", "default": true},
      "reuse_samples": {"type": "boolean", "default": true},
      "evaluate_mean": {"type": "boolean", "default": true}}},
    "parameters": {"type": "object", "default": {}, "properties": {
      "mean": {"type": ["array", "null"], "items": {"type": "number"}, "default": null, "description": "μ0; null = 0.5 per weight, κ0 = 0"},
      "variance": {"type": ["array", "null"], "items": {"type": "number", "exclusiveMinimum": 0}, "default": null,
        "description": "Σ0 = diag(variance); null = 0.5 per weight, 1 for κ"}}},
    "greedy": {"type": "object", "default": {}, "properties": {
      "r_lower": {"type": "number", "exclusiveMinimum": 0, "default": 0.05},
      "r_upper": {"type": "number", "exclusiveMinimum": 0, "default": 1.0},
      "shrink": {"type": "number", "minimum": 1, "default": 1.01, "description": "an improvement at r sets the upper bound to shrink · r"}}},
    "epochs": {"type": "integer", "minimum": 1, "maximum": 10000, "default": 20},
    "samples": {"type": "integer", "minimum": 2, "maximum": 10000, "default": 10},
    "seed": {"type": "integer", "minimum": 0, "default": 1},
    "rollout_time_limit_s": {"type": "number", "exclusiveMinimum": 0, "default": 600, "unit": "s",
      "description": "a rollout still running after this is killed and scores min_reward"},
    "output_dir": {"type": "string", "default": "", "description": "\"\" = runs/learn_ctrl_<config name>"}
  }})json");
  return schema;
}

std::string JsonSet(const std::string& pointer, const json& value) { return pointer + "=" + value.dump(); }

}  // namespace

// The weights of θ and the structure flags as --set arguments of `clothmpc run`.
std::vector<std::string> WeightSets(const CtrlProblem& p, const Eigen::VectorXd& theta) {
  const learn::AxisWeights w = learn::WeightsFromTheta(p.structure, theta);
  return {JsonSet("/controller/q", json::array({w.q[0], w.q[1], w.q[2]})),
          JsonSet("/controller/r", json::array({w.r[0], w.r[1], w.r[2]})),
          JsonSet("/controller/kappa", nullptr),
          JsonSet("/controller/penalty", p.du ? "du" : "u"),
          JsonSet("/controller/adaptive_q", p.adaptive ? "joint" : "off")};
}

CtrlProblem LoadCtrlProblem(const fs::path& config_path, const std::vector<std::string>& sets, const std::string& out_flag) {
  CtrlProblem p;
  p.config_path = config_path;
  p.doc = config::Load(config_path);
  for (const std::string& s : sets) config::ApplySet(p.doc, s);
  config::Validator validator([](const std::string&, const std::string&, std::string*) -> const json* { return nullptr; });
  const std::vector<config::Issue> issues = validator.Validate(p.doc, LearnControllerSchema());
  if (!issues.empty()) throw InputError(IssueLines(issues));
  const json& v = p.doc.value;
  p.structure = learn::ParseWeightStructure(v["structure"].get<std::string>());
  p.reward_time = v["reward"] == "RwdET";
  p.adaptive = v["q"] == "adaptive";
  p.du = v["penalty"] == "du";
  p.greedy = v["learner"] == "greedy";
  if (p.greedy && p.structure != WeightStructure::kW1) {
    throw InputError(Issue(p.doc, "/structure", "expected W1 with learner greedy (it searches r at q = 1)"));
  }
  if (p.greedy && !(v["greedy"]["r_lower"].get<double>() < v["greedy"]["r_upper"].get<double>())) {
    throw InputError(Issue(p.doc, "/greedy/r_upper", "expected a number > /greedy/r_lower"));
  }
  learn::InitialDistribution(p.structure, &p.mean0, &p.variance0);
  const size_t d = static_cast<size_t>(p.mean0.size());
  std::string names;
  for (const std::string& n : learn::WeightParamNames(p.structure)) names += (names.empty() ? "" : ", ") + n;
  for (const char* key : {"mean", "variance"}) {
    const json& a = v["parameters"][key];
    if (a.is_null()) continue;
    const std::string ptr = std::string("/parameters/") + key;
    if (a.size() != d) throw InputError(Issue(p.doc, ptr, "expected " + std::to_string(d) + " numbers (" + names + ")"));
    Eigen::VectorXd& x = std::string(key) == "mean" ? p.mean0 : p.variance0;
    for (size_t i = 0; i < d; ++i) x[static_cast<Eigen::Index>(i)] = a[i].get<double>();
  }
  if (!p.greedy && !learn::FeasibleWeights(p.structure, p.mean0)) {
    throw InputError(Issue(p.doc, "/parameters/mean", "expected weights in [0, 1], not all 0 (" + names + ")"));
  }

  // The experiment, validated with its overrides and the initial weights: a rollout can then
  // only fail at run time.
  const std::string exp = v["experiment"].get<std::string>();
  p.experiment = fs::path(exp).is_absolute() ? fs::path(exp) : (p.doc.DirOf("/experiment") / exp).lexically_normal();
  std::error_code ec;
  if (!fs::is_regular_file(p.experiment, ec)) throw InputError(Issue(p.doc, "/experiment", "expected a run config file (resolved to " + p.experiment.string() + ")"));
  for (auto it = v["set"].begin(); it != v["set"].end(); ++it) {
    if (it.key().empty() || it.key()[0] != '/') throw InputError(Issue(p.doc, "/set", "expected JSON pointers such as \"/solver/plugin\" as keys"));
    p.sets.push_back(JsonSet(it.key(), it.value()));
  }
  std::vector<std::string> check = p.sets;
  for (const std::string& s : WeightSets(p, p.greedy ? Eigen::VectorXd(Eigen::Vector2d(1.0, 0.2)) : p.mean0)) check.push_back(s);
  runner::ValidatedConfig cfg;
  try {
    cfg = runner::LoadAndValidate(p.experiment, check);
  } catch (const InputError& e) {
    throw InputError(config_path.string() + ": /experiment (" + p.experiment.string() + ") with /set: ", e);
  }
  const runner::ExperimentSpec experiment = runner::ParseExperimentSpec(cfg.doc);
  p.ts_s = experiment.controller.ts_s;
  p.horizon = experiment.controller.horizon_steps;
  p.trajectory = experiment.reference.kind == runner::ReferenceSpec::Trajectory::kNumbered ? experiment.reference.number : 0;
  p.out = !out_flag.empty() ? fs::path(out_flag)
          : !v["output_dir"].get<std::string>().empty() ? fs::path(v["output_dir"].get<std::string>())
                                                         : fs::path("runs") / ("learn_ctrl_" + config_path.stem().string());
  return p;
}

}  // namespace clothmpc::learning::tuning
