// `clothmpc learn model CONFIG` and `clothmpc learn model --all`: the authors' identification
// of the linear COM (docs/method.md §4.2) for any model plug-in with a parameter list: open-loop
// rollouts on real recordings (runner::Replay, the authors' sim_ol_theta_realcloth), the
// row-weighted reward, REPS (core/learn, §4.1) or an NLopt learner.
#include "commands.h"
#include "learn_util.h"

#include <unistd.h>

#include <chrono>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Eigenvalues>
#include <nlohmann/json.hpp>

#include "clothmpc/common/atomic_file.h"
#include "clothmpc/common/csv.h"
#include "clothmpc/common/error.h"
#include "clothmpc/common/paths.h"
#include "clothmpc/config/config.h"
#include "clothmpc/config/schema.h"
#include "clothmpc/learn/nlopt_learner.h"
#include "clothmpc/learn/reps.h"
#include "clothmpc/loader/components.h"
#include "clothmpc/recording/pack_import.h"
#include "clothmpc/recording/recording.h"
#include "clothmpc/runner/experiment.h"
#include "clothmpc/runner/horizon.h"
#include "clothmpc/runner/replay.h"

namespace clothmpc::app {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using Clock = std::chrono::steady_clock;


// ---------------------------------------------------------------------------------------------
// The config of a learning run (configs/learn/*.json), validated like the experiment configs.
// ---------------------------------------------------------------------------------------------

const json& LearnSchema() {
  static const json schema = json::parse(R"json({
  "type": "object", "required": ["model", "recordings", "n", "ts_s", "parameters"],
  "properties": {
    "description": {"type": "string", "default": "", "description": "free text"},
    "plugin_path": {"type": "array", "items": {"type": "string"}, "default": [], "description": "extra plug-in folders"},
    "model": {"x-component": "model", "description": "the model whose parameters are learned (n_rows/n_cols default to n)"},
    "recordings": {"type": "array", "minItems": 1, "items": {"type": "string"},
      "description": "canonical recording folders (meta.json) or pack mesh CSVs (known by their first line rec_ns,stamp_ns,seq,n,x0,.., whatever their name; imported with /import at ts_s); \"data:PATH\" is relative to the data pack, other relative paths to this file"},
    "n": {"type": "integer", "minimum": 2, "maximum": 50, "description": "mesh side of the model; recordings are reduced (nested) or resampled to it"},
    "ts_s": {"type": "number", "minimum": 0.001, "maximum": 1, "unit": "s", "description": "the model's step and the recordings' resampling step (at least 1 ms: no model of the project steps finer)"},
    "import": {"type": "object", "default": {}, "description": "processing of pack mesh CSVs (docs/method.md §6)", "properties": {
      "smoothing": {"type": "string", "enum": ["three_tap", "gaussian", "none"], "default": "three_tap", "description": "three_tap reproduces the authors' recorded rewards"},
      "outliers": {"type": "boolean", "default": false, "description": "the 4 cm outlier replacement (unused by the authors)"},
      "trim": {"type": "boolean", "default": true, "description": "trim to the moving span, pad 50 still samples"}}},
    "learner": {"type": "string", "enum": ["reps", "bobyqa", "subplex", "crs2"], "default": "reps"},
    "objective": {"type": "string", "enum": ["reward", "horizon"], "default": "reward",
      "description": "reward: the authors' row-weighted open-loop reward (paper Sec. IV-A); horizon: minus the mean square lower-corner error [cm^2] at the MPC's horizon, predicted from every start frame's state (clothmpc replay --horizon-s)"},
    "horizon": {"type": "object", "default": {}, "description": "the horizon prediction (objective horizon, and the validation's horizon scores)", "properties": {
      "horizon_s": {"type": "number", "minimum": 0.01, "maximum": 5, "default": 0.5, "unit": "s", "description": "H, the MPC's Hp Ts"},
      "every_s": {"type": "number", "minimum": 0, "maximum": 5, "default": 0.1, "unit": "s", "description": "spacing of the start frames (0 = every frame)"},
      "velocity": {"type": "string", "enum": ["backward", "central", "zero"], "default": "backward", "description": "the start velocity from the frames"},
      "start": {"type": "string", "enum": ["state", "reset", "offset"], "default": "state", "description": "what each window starts from (clothmpc replay --horizon-start)"}}},
    "reps": {"type": "object", "default": {}, "properties": {
      "epsilon": {"type": "number", "exclusiveMinimum": 0, "default": 0.5, "description": "KL bound of the dual"},
      "min_reward": {"type": "number", "default": -1000, "description": "rewards are saturated below at this (minRwd)"},
      "extra_exploration": {"type": "boolean", "default": true, "description": "sample from Σ + λI, λ = mean singular value of Σ / 5 (UseLambda)"},
      "reuse_samples": {"type": "boolean", "default": true, "description": "update with this and the previous epoch's samples"},
      "evaluate_mean": {"type": "boolean", "default": true, "description": "roll out the updated mean once per epoch (the authors' RWMW)"}}},
    "nlopt": {"type": "object", "default": {}, "properties": {
      "max_evaluations": {"type": "integer", "minimum": 1, "default": 2500},
      "xtol_rel": {"type": "number", "exclusiveMinimum": 0, "default": 1e-6},
      "target_reward": {"type": ["number", "null"], "default": null, "description": "stop once a reward >= this is found (learner comparison)"},
      "population": {"type": "integer", "minimum": 0, "default": 0, "description": "CRS2 population (0 = NLopt's 10 (d + 1))"}}},
    "validation_recordings": {"type": "array", "items": {"type": "string"}, "default": [],
      "description": "recordings never used for fitting: result.json reports the lower-corner RMSE of the initial and the learned θ on each"},
    "parameters": {"type": "object", "required": ["scale", "mean", "variance", "lower", "upper"],
      "description": "the learner works on θ_norm with θ = θ_norm ⊙ scale (the authors' ThMask)", "properties": {
      "free": {"type": ["array", "null"], "items": {"type": "string"}, "default": null,
        "description": "names of the parameters to learn; the others stay at mean ⊙ scale (null = all)"},
      "scale": {"type": "array", "items": {"type": "number"}, "description": "θ = θ_norm ⊙ scale, one per model parameter"},
      "mean": {"type": "array", "items": {"type": "number"}, "description": "μ0 (normalised)"},
      "variance": {"type": "array", "items": {"type": "number", "exclusiveMinimum": 0}, "description": "Σ0 = diag(variance) (normalised)"},
      "lower": {"type": "array", "items": {"type": "number"}, "description": "box (normalised): REPS redraws samples outside it, NLopt searches in it"},
      "upper": {"type": "array", "items": {"type": "number"}}}},
    "epochs": {"type": "integer", "minimum": 1, "default": 40, "description": "REPS epochs"},
    "samples": {"type": "integer", "minimum": 2, "default": 50, "description": "REPS samples per epoch (M)"},
    "seed": {"type": "integer", "minimum": 0, "default": 1},
    "output_dir": {"type": "string", "default": "", "description": "\"\" = runs/learn_<config name>"}
  }})json");
  return schema;
}

// Everything a learning run needs, checked before anything is written.
struct Problem {
  runner::ValidatedConfig cfg;
  fs::path config_path;
  int n = 0;
  double ts_s = 0;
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

recording::PackProcessing ImportSteps(const json& imp, double ts_s) {
  recording::PackProcessing steps;  // the authors' first recipe by default (learnt_rewards_test)
  steps.smoothing = imp["smoothing"].get<std::string>();
  steps.outliers = imp["outliers"].get<bool>();
  steps.trim = imp["trim"].get<bool>();
  steps.resample_ts_s = ts_s;
  return steps;
}

// A pack mesh CSV through the authors' processing, or a canonical recording folder.
recording::Recording LoadRecording(const fs::path& path, const recording::PackProcessing& steps) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) {
    // Any frame times: a recording not uniform at the model's step is replayed on the model's
    // own steps and compared at each frame's time (runner::Replay).
    return recording::Read(path);
  }
  // A pack mesh CSV is known by its header, whatever its name.
  std::string why;
  if (recording::IsPackMeshFile(path, &why)) {
    const recording::Recording raw = recording::ReadPackMesh(path);
    return recording::Process(raw, recording::ReadCameraPose(recording::CameraPoseFileFor(path, raw.grid.n_rows)), steps);
  }
  throw InputError(why + "; expected a recording folder (meta.json) or a pack mesh CSV (first line rec_ns,stamp_ns,seq,n,x0,..,y0,..,z0,..)");
}

fs::path ResolveRecording(const config::Document& doc, const std::string& pointer, const std::string& s) {
  if (s.rfind("data:", 0) == 0) {
    const fs::path data = DataDir();
    if (data.empty()) {
      throw InputError(Issue(doc, pointer, "the authors' data pack is not found ($CLOTHMPC_DATA, else ../shared/data next to the project)"));
    }
    return data / s.substr(5);
  }
  const fs::path p = s;
  return p.is_absolute() ? p : doc.DirOf(pointer) / p;
}

std::string RecordingName(const fs::path& path) {
  std::error_code ec;
  return fs::is_directory(path, ec) ? path.filename().string() : recording::PackRecordingName(path);
}

Eigen::VectorXd Numbers(const json& a) {
  Eigen::VectorXd v(static_cast<Eigen::Index>(a.size()));
  for (size_t i = 0; i < a.size(); ++i) v[static_cast<Eigen::Index>(i)] = a[i].get<double>();
  return v;
}

Problem LoadProblem(const fs::path& config_path, const std::vector<std::string>& sets, const std::string& out_flag) {
  Problem p;
  p.config_path = config_path;
  p.sets = sets;
  config::Document& doc = p.cfg.doc;
  doc = config::Load(config_path);
  for (const std::string& s : sets) config::ApplySet(doc, s);
  json& v = doc.value;
  p.cfg.registry.Scan(loader::SearchPath(runner::PluginFolders(doc)));
  // The model's mesh is n x n unless the entry says otherwise (then it must agree).
  std::vector<config::Issue> issues;
  if (v.contains("n") && v["n"].is_number_integer() && v.contains("model") && v["model"].is_object()) {
    for (const char* key : {"n_rows", "n_cols"}) {
      if (!v["model"].contains(key)) {
        v["model"][key] = v["n"];
        doc.origin[std::string("/model/") + key] = doc.OriginOf("/n");
      } else if (v["model"][key] != v["n"]) {
        issues.push_back({"/model/" + std::string(key),
                          Issue(doc, "/model/" + std::string(key), "expected the learning run's n = " + v["n"].dump())});
      }
    }
  }
  config::Validator validator([&](const std::string& kind, const std::string& name, std::string* allowed) -> const json* {
    const loader::Plugin* plugin = p.cfg.registry.Find(loader::KindFromName(kind), name);
    if (plugin == nullptr) {
      *allowed = p.cfg.registry.KnownText(loader::KindFromName(kind));
      return nullptr;
    }
    return &plugin->schema;
  });
  for (const config::Issue& i : validator.Validate(doc, LearnSchema())) issues.push_back(i);
  if (!issues.empty()) throw InputError(IssueLines(issues));

  p.n = v["n"].get<int>();
  p.ts_s = v["ts_s"].get<double>();
  p.horizon_objective = v["objective"] == "horizon";
  p.horizon.horizon_s = v["horizon"]["horizon_s"].get<double>();
  p.horizon.every_s = v["horizon"]["every_s"].get<double>();
  p.horizon.velocity = runner::ParseVelocityEstimate(v["horizon"]["velocity"].get<std::string>());
  p.horizon.start = runner::ParseHorizonStart(v["horizon"]["start"].get<std::string>());
  // The model (also checks that it can be created at this step) and its parameter list.
  std::unique_ptr<loader::ModelComponent> model = runner::CreateModel(p.cfg, "/model", p.ts_s);
  p.param_names = model->ParamNames();
  const size_t d = p.param_names.size();
  if (d == 0) throw InputError(Issue(doc, "/model/plugin", "a model plug-in with learnable parameters (this one has none)"));
  std::string names;
  for (const std::string& s : p.param_names) names += (names.empty() ? "" : ", ") + s;
  for (const char* key : {"scale", "mean", "variance", "lower", "upper"}) {
    const std::string ptr = std::string("/parameters/") + key;
    if (v["parameters"][key].size() != d) {
      issues.push_back({ptr, Issue(doc, ptr, "expected " + std::to_string(d) + " numbers, one per parameter of " + model->name() + " (" + names + ")")});
    }
  }
  if (!issues.empty()) throw InputError(IssueLines(issues));
  p.scale = Numbers(v["parameters"]["scale"]);
  p.full_mean0 = Numbers(v["parameters"]["mean"]);
  Eigen::VectorXd variance = Numbers(v["parameters"]["variance"]);
  Eigen::VectorXd lower = Numbers(v["parameters"]["lower"]), upper = Numbers(v["parameters"]["upper"]);
  p.mean0 = p.full_mean0, p.variance0 = variance, p.lower = lower, p.upper = upper;
  for (size_t i = 0; i < d; ++i) {
    const Eigen::Index k = static_cast<Eigen::Index>(i);
    const std::string at = "/" + std::to_string(i);
    if (p.scale[k] == 0) issues.push_back({"", Issue(doc, "/parameters/scale" + at, "expected a non-zero number")});
    if (!(p.lower[k] < p.upper[k])) issues.push_back({"", Issue(doc, "/parameters/upper" + at, "expected a number > /parameters/lower" + at + " = " + std::to_string(p.lower[k]))});
    if (!(p.mean0[k] >= p.lower[k] && p.mean0[k] <= p.upper[k])) {
      issues.push_back({"", Issue(doc, "/parameters/mean" + at, "expected a number in [lower, upper] = [" + std::to_string(p.lower[k]) + ", " + std::to_string(p.upper[k]) + "]")});
    }
  }
  if (!issues.empty()) throw InputError(IssueLines(issues));
  // The free subset (e.g. ρ, δ, α of the FEM SOM): the learner only sees these.
  const json& free = v["parameters"]["free"];
  if (free.is_null()) {
    for (size_t i = 0; i < d; ++i) p.free.push_back(static_cast<Eigen::Index>(i));
  } else {
    for (size_t j = 0; j < free.size(); ++j) {
      const auto it = std::find(p.param_names.begin(), p.param_names.end(), free[j].get<std::string>());
      const Eigen::Index k = static_cast<Eigen::Index>(it - p.param_names.begin());
      if (it == p.param_names.end() || std::find(p.free.begin(), p.free.end(), k) != p.free.end()) {
        throw InputError(Issue(doc, "/parameters/free/" + std::to_string(j), "expected a parameter of " + model->name() +
                                                                               " named once (" + names + ")"));
      }
      p.free.push_back(k);
    }
    if (p.free.empty()) throw InputError(Issue(doc, "/parameters/free", "expected at least one parameter (" + names + ")"));
  }
  // NLopt's local learners start with steps sqrt(variance); BOBYQA refuses a step that does
  // not fit in half the box, so say which one before anything runs or is written.
  if (v["learner"] != "reps") {
    for (Eigen::Index k : p.free) {
      const double step = std::sqrt(variance[k]), half = 0.5 * (upper[k] - lower[k]);
      if (!(step <= half)) {
        throw InputError(Issue(doc, "/parameters/variance/" + std::to_string(k),
                               "expected an initial step sqrt(variance) (here " + std::to_string(step) + ") of at most half the box of " +
                                   p.param_names[static_cast<size_t>(k)] + " (" + std::to_string(half) + ") for the NLopt learners"));
      }
    }
  }
  const Eigen::Index nf = static_cast<Eigen::Index>(p.free.size());
  p.mean0.resize(nf), p.variance0.resize(nf), p.lower.resize(nf), p.upper.resize(nf);
  for (Eigen::Index j = 0; j < nf; ++j) {
    const Eigen::Index k = p.free[static_cast<size_t>(j)];
    p.mean0[j] = p.full_mean0[k], p.variance0[j] = variance[k], p.lower[j] = lower[k], p.upper[j] = upper[k];
  }
  // The recordings, imported and brought to the model's grid once.
  const recording::PackProcessing steps = ImportSteps(v["import"], p.ts_s);
  for (size_t i = 0; i < v["recordings"].size(); ++i) {
    const std::string ptr = "/recordings/" + std::to_string(i);
    const std::string s = v["recordings"][i].get<std::string>();
    const fs::path path = ResolveRecording(doc, ptr, s);
    try {
      p.recordings.push_back(recording::ToGrid(LoadRecording(path, steps), {p.n, p.n}));
    } catch (const InputError& e) {
      throw InputError(Issue(doc, ptr, std::string(path.string()) + ": " + e.what()));
    }
    p.recording_names.push_back(RecordingName(path));
  }
  for (size_t i = 0; i < v["validation_recordings"].size(); ++i) {
    const std::string ptr = "/validation_recordings/" + std::to_string(i);
    const fs::path path = ResolveRecording(doc, ptr, v["validation_recordings"][i].get<std::string>());
    try {
      p.validation.push_back(recording::ToGrid(LoadRecording(path, steps), {p.n, p.n}));
    } catch (const InputError& e) {
      throw InputError(Issue(doc, ptr, std::string(path.string()) + ": " + e.what()));
    }
    p.validation_names.push_back(RecordingName(path));
  }
  p.out = !out_flag.empty() ? fs::path(out_flag)
          : !v["output_dir"].get<std::string>().empty() ? fs::path(v["output_dir"].get<std::string>())
                                                         : fs::path("runs") / ("learn_" + config_path.stem().string());
  return p;
}

// ---------------------------------------------------------------------------------------------
// The reward: the mean over the recordings of the authors' row-weighted reward (§4.2).
// ---------------------------------------------------------------------------------------------

// The bound of the horizon objective's stability guard (see Rollouts::Reward).
constexpr double kStableOpenLoopRmseM = 1.0;

// max |λ(A)| of a linear model at its last reset (the grasped rows' eigenvalue 1 included).
double SpectralRadius(const loader::ModelComponent& model) {
  const Eigen::MatrixXd A = model.GetLinear().A;
  return A.eigenvalues().cwiseAbs().maxCoeff();
}

class Rollouts {
 public:
  Rollouts(const Problem& p, int workers) : p_(p) {
    for (int w = 0; w < workers; ++w) models_.push_back(runner::CreateModel(p.cfg, "/model", p.ts_s));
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
    loader::ModelComponent& model = *models_[static_cast<size_t>(worker)];
    model.SetParams(Physical(free_norm));
    std::vector<runner::ReplayResult> out;
    for (const recording::Recording& r : recordings ? *recordings : p_.recordings) out.push_back(runner::Replay(model, r));
    return out;
  }

  /// The horizon prediction of every recording (default the training ones).
  std::vector<runner::HorizonResult> Horizons(const Eigen::VectorXd& free_norm, int worker,
                                              const std::vector<recording::Recording>* recordings = nullptr) {
    loader::ModelComponent& model = *models_[static_cast<size_t>(worker)];
    model.SetParams(Physical(free_norm));
    std::vector<runner::HorizonResult> out;
    for (const recording::Recording& r : recordings ? *recordings : p_.recordings) {
      out.push_back(runner::HorizonReplay(model, r, p_.horizon));
    }
    return out;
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
  const Problem& p_;
  std::vector<std::unique_ptr<loader::ModelComponent>> models_;
};

// Pooled held-out scores of one θ: open loop and at the horizon, each beside its baseline.
struct ValidationSummary {
  double open_loop = 0, open_loop_rigid = 0;      // sums of per-recording RMSE [m]
  double at_h2 = 0, rigid_at_h2 = 0, cv_at_h2 = 0;  // sums of per-recording MSE at the horizon [m^2]
  int recordings = 0, horizons = 0, beats_open_loop = 0, beats_at_h = 0;
  void Add(const runner::ReplayResult& r, const runner::HorizonResult* h) {
    ++recordings;
    open_loop += r.lower_corner_rmse_m;
    open_loop_rigid += r.rigid_lower_corner_rmse_m;
    beats_open_loop += r.skill_vs_rigid > 0;
    if (h == nullptr) return;
    ++horizons;
    at_h2 += h->model.at_horizon_m * h->model.at_horizon_m;
    rigid_at_h2 += h->rigid.at_horizon_m * h->rigid.at_horizon_m;
    cv_at_h2 += h->constant_velocity.at_horizon_m * h->constant_velocity.at_horizon_m;
    beats_at_h += h->skill_vs_rigid() > 0;
  }
  json Json() const {
    json j = {{"recordings", recordings},
              {"open_loop_mean_rmse_m", open_loop / recordings},
              {"open_loop_rigid_mean_rmse_m", open_loop_rigid / recordings},
              {"open_loop_skill_of_means", open_loop_rigid > 0 ? 1 - open_loop / open_loop_rigid : 0.0},
              {"open_loop_beats_rigid_on", beats_open_loop}};
    if (horizons > 0) {
      const double m = std::sqrt(at_h2 / horizons), r = std::sqrt(rigid_at_h2 / horizons), c = std::sqrt(cv_at_h2 / horizons);
      j["horizon_rms_m"] = m;
      j["horizon_rigid_rms_m"] = r;
      j["horizon_constant_velocity_rms_m"] = c;
      j["horizon_skill_vs_rigid"] = r > 0 ? 1 - m / r : 0.0;
      j["horizon_skill_vs_constant_velocity"] = c > 0 ? 1 - m / c : 0.0;
      j["horizon_beats_rigid_on"] = beats_at_h;
    }
    return j;
  }
};

struct Outcome {
  Eigen::VectorXd theta;  ///< physical
  double reward = 0;
  long rollouts = 0;
  double wall_s = 0;
};

// The learned θ as a config that `clothmpc replay` and `clothmpc run` take: the model entry with
// every parameter written out (the linear COM's θ as its stiffness/damping vectors), the step,
// and in the description the command and the data that made it.
json FittedConfig(const Problem& p, const Eigen::VectorXd& theta, const std::string& learner, int threads) {
  json entry = p.cfg.doc.value["model"];
  static const std::map<std::string, std::pair<std::string, int>> kVectorParams = {
      {"kx_n_per_m", {"stiffness_n_per_m", 0}}, {"ky_n_per_m", {"stiffness_n_per_m", 1}},
      {"kz_n_per_m", {"stiffness_n_per_m", 2}}, {"bx_n_s_per_m", {"damping_n_s_per_m", 0}},
      {"by_n_s_per_m", {"damping_n_s_per_m", 1}}, {"bz_n_s_per_m", {"damping_n_s_per_m", 2}}};
  for (size_t i = 0; i < p.param_names.size(); ++i) {
    const double value = theta[static_cast<Eigen::Index>(i)];
    const auto it = kVectorParams.find(p.param_names[i]);
    if (it == kVectorParams.end()) {
      entry[p.param_names[i]] = value;
    } else {
      if (!entry[it->second.first].is_array()) entry[it->second.first] = json::array({0.0, 0.0, 0.0});
      entry[it->second.first][it->second.second] = value;
    }
  }
  const json& v = p.cfg.doc.value;
  std::string command = "clothmpc learn model " + p.config_path.string();
  for (const std::string& s : p.sets) command += " --set " + s;
  if (threads > 1) command += " -j " + std::to_string(threads);
  auto names = [](const std::vector<std::string>& list) {
    std::string out;
    for (const std::string& s : list) out += (out.empty() ? "" : ", ") + s;
    return out.empty() ? std::string("none") : out;
  };
  const bool linear = entry.value("plugin", std::string()) == "model/linear_com";
  const std::string slot = linear ? "com" : "som";
  char horizon[96];
  std::snprintf(horizon, sizeof(horizon), "minus the mean square lower-corner error at the horizon %.3g s",
                p.horizon.horizon_s);
  json out = {{"description",
               entry.value("plugin", std::string("model")) + " " + std::to_string(p.n) + "x" + std::to_string(p.n) +
                   " at Ts " + Num(p.ts_s, "%.3g") + " s, fitted by `" + command + "` (learner " + learner +
                   ", objective: " + (p.horizon_objective ? std::string(horizon) : std::string("the authors' row-weighted open-loop reward")) +
                   ", import smoothing " + v["import"]["smoothing"].get<std::string>() + "). Training recordings: " +
                   names(p.recording_names) + ". Held out: " + names(p.validation_names) +
                   ". Replay: clothmpc replay THIS --model /" + slot + " --recording DIR."},
              {slot, entry},
              {"controller", {{"ts_s", p.ts_s},
                              {"horizon_steps", std::max(1, static_cast<int>(std::lround(p.horizon.horizon_s / p.ts_s)))}}}};
  return out;
}

Outcome Learn(const Problem& p, int threads, bool quiet) {
  const json& v = p.cfg.doc.value;
  const std::string learner = v["learner"];
  const int workers = learner == "reps" ? threads : 1;
  Rollouts rollouts(p, workers);
  CheckOrWriteResolvedConfig(p.cfg.doc.value, p.out);
  const learn::RewardFunction reward = [&](const Eigen::VectorXd& x, int w) { return rollouts.Reward(x, w); };
  const bool in_place = ::isatty(2) != 0;
  char label[64];
  std::snprintf(label, sizeof(label), "%s n%d Ts%.0fms", learner.c_str(), p.n, p.ts_s * 1e3);
  Outcome o;
  const Clock::time_point t0 = Clock::now();
  Eigen::VectorXd theta_norm;
  json details;
  if (learner == "reps") {
    learn::RepsOptions ro;
    const json& r = v["reps"];
    ro.samples = v["samples"];
    ro.epochs = v["epochs"];
    ro.seed = v["seed"];
    ro.epsilon = r["epsilon"];
    ro.min_reward = r["min_reward"];
    ro.extra_exploration = r["extra_exploration"];
    ro.reuse_samples = r["reuse_samples"];
    ro.evaluate_mean = r["evaluate_mean"];
    ro.threads = threads;
    ro.checkpoint_dir = p.out / "epochs";
    ro.progress = quiet ? nullptr : &std::cerr;
    ro.progress_in_place = in_place;
    ro.label = label;
    const Eigen::VectorXd lo = p.lower, hi = p.upper;
    const learn::RepsResult res = learn::RunReps(
        p.mean0, p.variance0.asDiagonal().toDenseMatrix(), reward,
        [&](const Eigen::VectorXd& x) { return (x.array() >= lo.array()).all() && (x.array() <= hi.array()).all(); }, ro);
    theta_norm = res.mean;  // the authors' learned θ is the final mean of the search distribution
    o.rollouts = res.rollouts;
    details = {{"epochs", res.epochs.size()}, {"resumed_from_epoch", res.resumed_from},
               {"best_sample_reward", res.best_reward},
               {"best_sample_theta_norm", std::vector<double>(res.best_theta.data(), res.best_theta.data() + res.best_theta.size())},
               {"final_covariance_diagonal", [&] {
                 // diagonal() is a strided view: copy it, its data() is the first column.
                 const Eigen::VectorXd d = res.cov.diagonal();
                 return std::vector<double>(d.data(), d.data() + d.size());
               }()},
               {"epochs_wall_s", [&] { double s = 0; for (const auto& e : res.epochs) s += e.elapsed_s; return s; }()}};
  } else {
    learn::NloptLearnerOptions no;
    const json& n = v["nlopt"];
    no.algorithm = learner;
    no.lower = p.lower;
    no.upper = p.upper;
    no.initial_step = p.variance0.cwiseSqrt();
    no.max_evaluations = n["max_evaluations"];
    no.xtol_rel = n["xtol_rel"];
    if (!n["target_reward"].is_null()) no.target_reward = n["target_reward"];
    no.population = n["population"];
    no.seed = v["seed"];
    no.min_reward = v["reps"]["min_reward"];
    no.progress = quiet ? nullptr : &std::cerr;
    no.progress_in_place = in_place;
    no.label = label;
    const learn::NloptLearnerResult res = learn::RunNloptLearner(p.mean0, reward, no);
    learn::WriteEvaluations(p.out / "evaluations.csv", res.history);
    theta_norm = res.best_theta;
    o.rollouts = res.evaluations;
    details = {{"stop_reason", res.stop_reason}, {"evaluations_to_target", res.evaluations_to_target},
               {"seconds_to_target", res.seconds_to_target}};
  }
  o.wall_s = std::chrono::duration<double>(Clock::now() - t0).count();
  o.theta = rollouts.Physical(theta_norm);
  // The result: θ, its reward and its fit on every training recording.
  const std::vector<runner::ReplayResult> replays = rollouts.Replays(theta_norm, 0);
  json per = json::array();
  double sum = 0;
  for (size_t i = 0; i < replays.size(); ++i) {
    sum += replays[i].reward;
    per.push_back({{"recording", p.recording_names[i]}, {"reward_cm2", replays[i].reward},
                   {"lower_corner_rmse_m", replays[i].lower_corner_rmse_m}, {"frames", replays[i].t_s.size()}});
  }
  o.reward = p.horizon_objective ? rollouts.Reward(theta_norm, 0) : sum / static_cast<double>(replays.size());
  // Held-out recordings: the initial and the learned θ, so the fit's gain is visible, each
  // beside the no-model baselines, open loop and at the horizon.
  json validation = json::array();
  if (!p.validation.empty()) {
    const std::vector<runner::ReplayResult> before = rollouts.Replays(p.mean0, 0, &p.validation);
    const std::vector<runner::ReplayResult> after = rollouts.Replays(theta_norm, 0, &p.validation);
    std::vector<runner::HorizonResult> hb, ha;
    try {
      hb = rollouts.Horizons(p.mean0, 0, &p.validation);
    } catch (const RuntimeError&) {
      // the initial θ may diverge from a measured state; its horizon scores are then absent
    }
    ha = rollouts.Horizons(theta_norm, 0, &p.validation);
    ValidationSummary sum_before, sum_after;
    for (size_t i = 0; i < after.size(); ++i) {
      json row = {{"recording", p.validation_names[i]}, {"lower_corner_rmse_m_initial", before[i].lower_corner_rmse_m},
                  {"lower_corner_rmse_m_learned", after[i].lower_corner_rmse_m},
                  {"rigid_lower_corner_rmse_m", after[i].rigid_lower_corner_rmse_m},
                  {"skill_initial", before[i].skill_vs_rigid}, {"skill_learned", after[i].skill_vs_rigid},
                  {"reward_cm2_initial", before[i].reward}, {"reward_cm2_learned", after[i].reward},
                  {"horizon_learned", runner::HorizonJson(ha[i])}};
      if (!hb.empty()) row["horizon_initial"] = runner::HorizonJson(hb[i]);
      validation.push_back(row);
      sum_before.Add(before[i], hb.empty() ? nullptr : &hb[i]);
      sum_after.Add(after[i], &ha[i]);
    }
    details["validation_initial"] = sum_before.Json();
    details["validation_learned"] = sum_after.Json();
    details["validation_mean_lower_corner_rmse_m_initial"] = sum_before.open_loop / static_cast<double>(after.size());
    details["validation_mean_lower_corner_rmse_m_learned"] = sum_after.open_loop / static_cast<double>(after.size());
  }
  std::string row = std::to_string(p.n) + "," + Num(p.ts_s, "%.10g");
  for (Eigen::Index i = 0; i < o.theta.size(); ++i) row += "," + Num(o.theta[i]);
  WriteFileAtomically(p.out / "lut_row.csv", row + "\n");
  json theta = json::object();
  for (size_t i = 0; i < p.param_names.size(); ++i) theta[p.param_names[i]] = o.theta[static_cast<Eigen::Index>(i)];
  json result = {{"learner", learner}, {"model", v["model"]["plugin"]}, {"n", p.n}, {"ts_s", p.ts_s},
                 {"theta", theta}, {"free", [&] {
                   std::vector<std::string> f;
                   for (Eigen::Index k : p.free) f.push_back(p.param_names[static_cast<size_t>(k)]);
                   return f;
                 }()}, {"theta_norm", std::vector<double>(theta_norm.data(), theta_norm.data() + theta_norm.size())},
                 {"reward_cm2", o.reward}, {"recordings", per}, {"validation", validation}, {"rollouts", o.rollouts},
                 {"rollout_meaning", "one θ replayed on every recording"}, {"wall_s", o.wall_s},
                 {"threads", workers}, {"details", details}};
  WriteFileAtomically(p.out / "result.json", result.dump(2) + "\n");
  WriteFileAtomically(p.out / "fitted.json", FittedConfig(p, o.theta, learner, workers).dump(2) + "\n");
  if (!quiet) {
    std::printf("%s: reward %.5g cm^2 (mean over %zu recordings), %ld rollouts, %.1f s\n  theta", label, o.reward,
                replays.size(), o.rollouts, o.wall_s);
    for (size_t i = 0; i < p.param_names.size(); ++i) std::printf(" %s=%.6g", p.param_names[i].c_str(), o.theta[static_cast<Eigen::Index>(i)]);
    std::printf("\n  wrote %s/{config.resolved.json, %s, lut_row.csv, result.json, fitted.json}\n", p.out.string().c_str(),
                learner == "reps" ? "epochs/" : "evaluations.csv");
  }
  return o;
}

// ---------------------------------------------------------------------------------------------
// --per-recording: the authors' own procedure (docs/method.md §4.2): one learning run per
// recording, then the REPS-weighted mean (ε 0.5) of the learned θ by their final rewards,
// clipped at −1200 (analyze_model_results.m).
// ---------------------------------------------------------------------------------------------

Outcome LearnPerRecording(const Problem& p, int threads, bool quiet) {
  CheckOrWriteResolvedConfig(p.cfg.doc.value, p.out);
  const Clock::time_point t0 = Clock::now();
  Eigen::MatrixXd thetas(static_cast<Eigen::Index>(p.recordings.size()), static_cast<Eigen::Index>(p.param_names.size()));
  Eigen::VectorXd rewards(thetas.rows());
  json runs = json::array();
  long rollouts = 0;
  for (size_t i = 0; i < p.recordings.size(); ++i) {
    Problem sub = p;
    sub.recordings = {p.recordings[i]};
    sub.recording_names = {p.recording_names[i]};
    sub.validation.clear(), sub.validation_names.clear();
    sub.cfg.doc.value["recordings"] = json::array({p.cfg.doc.value["recordings"][i]});
    sub.cfg.doc.value["validation_recordings"] = json::array();
    sub.out = p.out / "per_recording" / p.recording_names[i];
    if (!quiet) std::fprintf(stderr, "[%zu/%zu] %s\n", i + 1, p.recordings.size(), p.recording_names[i].c_str());
    const Outcome o = Learn(sub, threads, quiet);
    thetas.row(static_cast<Eigen::Index>(i)) = o.theta.transpose();
    rewards[static_cast<Eigen::Index>(i)] = std::max(o.reward, -1200.0);
    rollouts += o.rollouts;
    runs.push_back({{"recording", p.recording_names[i]}, {"reward_cm2", o.reward}, {"folder", sub.out.string()}});
  }
  Outcome o;
  o.theta = learn::RepsWeightedMean(thetas, rewards, 0.5);
  o.rollouts = rollouts;
  // The combined θ on every recording (and the held-out ones).
  Rollouts ro(p, 1);
  Eigen::VectorXd free_norm(static_cast<Eigen::Index>(p.free.size()));
  for (size_t j = 0; j < p.free.size(); ++j) free_norm[static_cast<Eigen::Index>(j)] = o.theta[p.free[j]] / p.scale[p.free[j]];
  const std::vector<runner::ReplayResult> replays = ro.Replays(free_norm, 0);
  json per = json::array(), validation = json::array();
  double sum = 0;
  for (size_t i = 0; i < replays.size(); ++i) {
    sum += replays[i].reward;
    per.push_back({{"recording", p.recording_names[i]}, {"reward_cm2", replays[i].reward},
                   {"lower_corner_rmse_m", replays[i].lower_corner_rmse_m}});
  }
  o.reward = sum / static_cast<double>(replays.size());
  if (!p.validation.empty()) {
    const std::vector<runner::ReplayResult> v = ro.Replays(free_norm, 0, &p.validation);
    for (size_t i = 0; i < v.size(); ++i) {
      validation.push_back({{"recording", p.validation_names[i]}, {"lower_corner_rmse_m_learned", v[i].lower_corner_rmse_m},
                            {"reward_cm2_learned", v[i].reward}});
    }
  }
  o.wall_s = std::chrono::duration<double>(Clock::now() - t0).count();
  std::string row = std::to_string(p.n) + "," + Num(p.ts_s, "%.10g");
  for (Eigen::Index i = 0; i < o.theta.size(); ++i) row += "," + Num(o.theta[i]);
  WriteFileAtomically(p.out / "lut_row.csv", row + "\n");
  json theta = json::object();
  for (size_t i = 0; i < p.param_names.size(); ++i) theta[p.param_names[i]] = o.theta[static_cast<Eigen::Index>(i)];
  const json result = {{"learner", p.cfg.doc.value["learner"]}, {"combination", "reps_weighted_mean (ε 0.5, rewards clipped at -1200)"},
                       {"model", p.cfg.doc.value["model"]["plugin"]}, {"n", p.n}, {"ts_s", p.ts_s}, {"theta", theta},
                       {"reward_cm2", o.reward}, {"recordings", per}, {"validation", validation}, {"per_recording_runs", runs},
                       {"rollouts", o.rollouts}, {"wall_s", o.wall_s}};
  WriteFileAtomically(p.out / "result.json", result.dump(2) + "\n");
  if (!quiet) std::printf("per-recording runs combined: reward %.5g cm^2 over %zu recordings -> %s\n", o.reward, replays.size(), p.out.c_str());
  return o;
}

// ---------------------------------------------------------------------------------------------
// --all: the whole LUT and the report against the authors' LUT on valid_2021_05_27.
// ---------------------------------------------------------------------------------------------

struct LutRow {
  int n;
  double ts;
  Eigen::VectorXd theta;  // 7 physical values
};

std::vector<LutRow> ReadLut(const fs::path& file) {
  std::vector<LutRow> rows;
  for (const auto& r : ReadNumericCsv(file, {false, 9, false}).rows) {
    rows.push_back({static_cast<int>(r[0]), r[1], Eigen::Map<const Eigen::VectorXd>(r.data() + 2, 7)});
  }
  return rows;
}

// One LUT row replayed on one validation recording: the model's lower-corner RMSE and the
// no-model baseline's on the same frames (runner::ReplayResult).
struct ValidationFit {
  double rmse_m = 0, baseline_rmse_m = 0, skill = 0;
};

ValidationFit ValidationReplay(const loader::Registry& registry, int n, double ts, const Eigen::VectorXd& theta,
                               const recording::Recording& rec) {
  const json entry = {{"plugin", "model/linear_com"}, {"n_rows", n}, {"n_cols", n}, {"local_frame", false},
                      {"stiffness_n_per_m", {theta[0], theta[1], theta[2]}},
                      {"damping_n_s_per_m", {theta[3], theta[4], theta[5]}}, {"delta_l0z_m", theta[6]}};
  auto model = loader::Create<loader::ModelComponent>(registry, CLOTHMPC_KIND_MODEL, entry, {{"ts_s", ts}});
  const runner::ReplayResult r = runner::Replay(*model, rec);
  return {r.lower_corner_rmse_m, r.rigid_lower_corner_rmse_m, r.skill_vs_rigid};
}

// The θ of a finished row folder (lut_row.csv: n, Ts, 7 values); false when not finished.
bool ReadFinishedRow(const fs::path& dir, Eigen::VectorXd* theta) {
  std::error_code ec;
  if (!fs::is_regular_file(dir / "result.json", ec) || !fs::is_regular_file(dir / "lut_row.csv", ec)) return false;
  const std::vector<LutRow> rows = ReadLut(dir / "lut_row.csv");
  if (rows.size() != 1) return false;
  *theta = rows[0].theta;
  return true;
}

int LearnAll(const std::vector<std::string>& sets, const std::string& out_flag, int threads, bool quiet, bool report_only) {
  const fs::path out = out_flag.empty() ? fs::path("runs/learn_lut") : fs::path(out_flag);
  const fs::path data = DataDir();
  if (data.empty()) throw InputError("learn model --all: the authors' data pack is not found ($CLOTHMPC_DATA, else ../shared/data next to the project)");
  const fs::path valid_dir = data / "cloth_id" / "valid_2021_05_27";
  const fs::path authors_lut = data / "model" / "ThetaMdl_LUT.csv";
  // Validate every row's config and the validation data before anything runs.
  std::vector<Problem> problems;
  for (int n : {4, 7}) {
    for (int ts : {10, 15, 20, 25}) {
      const fs::path config = ProjectDir() / "configs" / "learn" / ("linear_com_n" + std::to_string(n) + "_ts" + std::to_string(ts) + ".json");
      problems.push_back(LoadProblem(config, sets, (out / ("n" + std::to_string(n) + "_ts" + std::to_string(ts))).string()));
    }
  }
  const std::vector<LutRow> theirs = ReadLut(authors_lut);
  // The session's mesh recordings by content (the campose and joints files are not).
  std::error_code ec;
  if (!fs::is_directory(valid_dir, ec)) throw InputError(valid_dir.string() + ": the validation session is not in the data pack");
  const std::vector<fs::path> valid_files = recording::ScanPackSession(valid_dir).meshes;
  if (valid_files.empty()) throw InputError(valid_dir.string() + ": no pack mesh recordings (first line rec_ns,stamp_ns,seq,n,x0,..)");

  const Clock::time_point t0 = Clock::now();
  std::vector<LutRow> ours;
  std::vector<Outcome> outcomes;
  std::vector<bool> finished;
  for (const Problem& p : problems) {
    if (report_only) {
      // --report: the rows learned so far (a long --all may still be running elsewhere).
      Eigen::VectorXd theta;
      finished.push_back(ReadFinishedRow(p.out, &theta));
      ours.push_back({p.n, p.ts_s, finished.back() ? theta : Eigen::VectorXd::Constant(7, NAN)});
      continue;
    }
    const Outcome o = Learn(p, threads, quiet);
    outcomes.push_back(o);
    ours.push_back({p.n, p.ts_s, o.theta});
    finished.push_back(true);
  }
  const long pending = std::count(finished.begin(), finished.end(), false);
  const double learn_s = std::chrono::duration<double>(Clock::now() - t0).count();
  std::string lut;
  for (const LutRow& r : ours) {
    if (!r.theta.allFinite()) continue;  // pending (--report)
    lut += std::to_string(r.n) + "," + Num(r.ts, "%.10g");
    for (Eigen::Index i = 0; i < 7; ++i) lut += "," + Num(r.theta[i]);
    lut += "\n";
  }
  std::error_code made;
  fs::create_directories(out, made);  // --report on a fresh DIR: no row folder has made it yet
  WriteFileAtomically(out / "ThetaMdl_LUT.csv", lut);

  // Validation: every recording of 2021-05-27 (vision 10 x 10), imported with the three-tap
  // recipe at each Ts, replayed with both LUT rows (10 -> 4 nested, 10 -> 7 bilinear).
  loader::Registry registry;
  registry.Scan(loader::SearchPath());
  std::ostringstream csv, md, vs;  // vs: the table against the no-model baseline
  csv << "n,ts_s,who,kx,ky,kz,bx,by,bz,dl0z,train_reward_cm2";
  std::vector<std::string> names;
  for (const fs::path& f : valid_files) {
    names.push_back(recording::PackRecordingName(f));
    csv << ",rmse_" << names.back() << "_m";
  }
  csv << ",rmse_mean_traj8_9_m,rmse_mean_all_m";
  for (const std::string& name : names) csv << ",baseline_rmse_" << name << "_m";
  for (const std::string& name : names) csv << ",skill_" << name;
  csv << ",baseline_rmse_mean_all_m,skill_mean_all,beats_baseline,recordings\n";
  md << "# Learned LUT vs the authors' (clothmpc learn model --all)\n\n"
     << "Training: train_2021_06_23 (configs/learn/*.json); validation: every recording of valid_2021_05_27\n"
     << "(vision 10 x 10, three-tap recipe, resampled to Ts), open loop from frame 0 at rest.\n"
     << "RMSE = open-loop lower-corner RMSE [cm]; reward = mean row-weighted training reward [cm²].\n"
     << "Baseline = the no-model baseline on the same frames (each lower corner moves rigidly with its\n"
     << "recorded upper corner from frame 0's offset); skill = 1 − RMSE / baseline RMSE (> 0: the row\n"
     << "beats the baseline), \"skill all\" the mean over the recordings and on how many it beats it.\n"
     << (report_only ? std::string("Report of the rows learned so far (--report); ") + std::to_string(pending) +
                           " of 8 pending (resume them with clothmpc learn model --all).\n\n"
                     : "Learning took " + Num(learn_s, "%.0f") + " s with -j " + std::to_string(threads) + ".\n\n")
     << "| n | Ts ms | who | kx | ky | kz | bx | by | bz | Δl0z m | train reward | RMSE traj 8–9 | RMSE all | baseline all | skill all |\n"
     << "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  vs << "| n | Ts ms | who";
  for (const std::string& name : names) vs << " | " << name;
  vs << " | all |\n|---|---|---";
  for (size_t j = 0; j <= names.size(); ++j) vs << "|---";
  vs << "|\n";
  // A skill cell: signed, ✗ when the row does not beat the baseline on that recording.
  auto skill_cell = [](double skill) { return Num(skill, "%+.2f") + (skill > 0 ? "" : " ✗"); };
  std::map<int, std::vector<recording::Recording>> valid_by_ts;
  double paper_ours = 0, paper_theirs = 0;
  for (size_t k = 0; k < problems.size(); ++k) {
    const Problem& p = problems[k];
    const int ts_ms = static_cast<int>(std::lround(p.ts_s * 1e3));
    if (!valid_by_ts.count(ts_ms)) {
      recording::PackProcessing steps;
      steps.resample_ts_s = p.ts_s;
      for (const fs::path& f : valid_files) {
        const recording::Recording raw = recording::ReadPackMesh(f);
        valid_by_ts[ts_ms].push_back(recording::Process(raw, recording::ReadCameraPose(recording::CameraPoseFileFor(f, raw.grid.n_rows)), steps));
      }
    }
    const LutRow* authors = nullptr;
    for (const LutRow& r : theirs) {
      if (r.n == p.n && std::abs(r.ts - p.ts_s) < 1e-9) authors = &r;
    }
    Rollouts train(p, 1);
    bool baseline_written = false;  // one baseline line per (n, Ts): both rows replay the same frames
    for (int who = 0; who < 2; ++who) {
      if (who == 1 && authors == nullptr) continue;
      if (who == 0 && !finished[k]) {
        md << "| " << p.n << " | " << ts_ms << " | **clothmpc** | pending ||||||||||||\n";
        continue;
      }
      const Eigen::VectorXd theta = who == 0 ? ours[k].theta : authors->theta;
      const double train_reward = train.Reward(theta.cwiseQuotient(p.scale), 0);
      double sum89 = 0, sum_all = 0, sum_baseline = 0, sum_skill = 0;
      int c89 = 0, beats = 0;
      std::vector<ValidationFit> fits;
      csv << p.n << "," << p.ts_s << "," << (who == 0 ? "clothmpc" : "authors");
      for (Eigen::Index i = 0; i < 7; ++i) csv << "," << Num(theta[i]);
      csv << "," << Num(train_reward);
      for (size_t j = 0; j < valid_files.size(); ++j) {
        fits.push_back(ValidationReplay(registry, p.n, p.ts_s, theta, valid_by_ts[ts_ms][j]));
        const double e = fits.back().rmse_m;
        csv << "," << Num(e, "%.6g");
        sum_all += e;
        sum_baseline += fits.back().baseline_rmse_m;
        sum_skill += fits.back().skill;
        beats += fits.back().skill > 0;
        if (names[j].find("_traj8_") != std::string::npos || names[j].find("_traj9_") != std::string::npos) sum89 += e, ++c89;
      }
      const double count = static_cast<double>(valid_files.size());
      const double m89 = c89 ? sum89 / c89 : NAN, mall = sum_all / count, mbase = sum_baseline / count, mskill = sum_skill / count;
      csv << "," << Num(m89, "%.6g") << "," << Num(mall, "%.6g");
      for (const ValidationFit& f : fits) csv << "," << Num(f.baseline_rmse_m, "%.6g");
      for (const ValidationFit& f : fits) csv << "," << Num(f.skill, "%.6g");
      csv << "," << Num(mbase, "%.6g") << "," << Num(mskill, "%.6g") << "," << beats << "," << valid_files.size() << "\n";
      md << "| " << p.n << " | " << ts_ms << " | " << (who == 0 ? "**clothmpc**" : "authors");
      for (Eigen::Index i = 0; i < 7; ++i) md << " | " << Num(theta[i], i == 6 ? "%.4f" : "%.4g");
      md << " | " << Num(train_reward, "%.3f") << " | " << Num(100 * m89, "%.2f") << " | " << Num(100 * mall, "%.2f")
         << " | " << Num(100 * mbase, "%.2f") << " | " << skill_cell(mskill) << " (" << beats << "/" << valid_files.size() << ") |\n";
      if (!baseline_written) {
        vs << "| " << p.n << " | " << ts_ms << " | baseline RMSE cm";
        for (const ValidationFit& f : fits) vs << " | " << Num(100 * f.baseline_rmse_m, "%.2f");
        vs << " | " << Num(100 * mbase, "%.2f") << " (mean) |\n";
        baseline_written = true;
      }
      vs << "| " << p.n << " | " << ts_ms << " | " << (who == 0 ? "**clothmpc** skill" : "authors skill");
      for (const ValidationFit& f : fits) vs << " | " << skill_cell(f.skill);
      vs << " | " << skill_cell(mskill) << " (mean), beats " << beats << "/" << valid_files.size() << " |\n";
      if (p.n == 4 && ts_ms == 15) {
        // The paper's figure (Fig. learn_model_evo): traj 8 trial 1 at 15 ms, Gaussian recipe.
        for (const fs::path& f : valid_files) {
          if (f.filename().string() != "n10_traj8_1_mesh.csv") continue;
          recording::PackProcessing g;
          g.resample_ts_s = p.ts_s;
          g.smoothing = "gaussian";
          const recording::Recording raw = recording::ReadPackMesh(f);
          const recording::Recording rec = recording::Process(raw, recording::ReadCameraPose(recording::CameraPoseFileFor(f, raw.grid.n_rows)), g);
          (who == 0 ? paper_ours : paper_theirs) = ValidationReplay(registry, p.n, p.ts_s, theta, rec).rmse_m;
        }
      }
    }
  }
  md << "\nThe paper's figure (n 4, Ts 15 ms, valid_2021_05_27 traj 8 trial 1, Gaussian recipe): paper 1.5 cm, "
     << "authors' LUT here " << Num(100 * paper_theirs, "%.2f") << " cm, clothmpc's LUT **" << Num(100 * paper_ours, "%.2f") << " cm**.\n"
     << "\n## Against the no-model baseline, per validation recording\n\n"
     << "Baseline lower-corner RMSE [cm] per (n, Ts) and each row's skill 1 − RMSE / baseline (✗: the row does not\n"
     << "beat the baseline on that recording).\n\n"
     << vs.str();
  WriteFileAtomically(out / "report.csv", csv.str());
  WriteFileAtomically(out / "report.md", md.str());
  if (!quiet) {
    if (pending > 0) std::printf("learn model --all --report: %ld of 8 rows pending\n", pending);
    if (!report_only) std::printf("learn model --all: 8 rows in %.0f s; ", learn_s);
    std::printf("paper figure (n4 Ts15 traj8_1 gaussian): ours %.2f cm, authors %.2f cm, paper 1.5 cm\n",
                100 * paper_ours, 100 * paper_theirs);
    std::printf("  wrote %s/{ThetaMdl_LUT.csv, report.md, report.csv, n*_ts*/}\n", out.string().c_str());
  }
  return 0;
}

}  // namespace

const CommandSpec& LearnModelSpec() {
  static const CommandSpec spec = {
      "learn model",
      "identify a model's parameters from recordings (REPS, NLopt)",
      {{"CONFIG", {"--set", "-j", "--out", "--per-recording", "--quiet"}, true},
       {"--all", {"--report", "--set", "-j", "--out", "--quiet"}, true}},
      "Identifies the parameters of a model plug-in from real recordings (docs/method.md §4.2): each\n"
      "candidate θ is replayed open loop on every recording (frame 0 at rest, driven by the\n"
      "recorded upper corners) and scored by the authors' row-weighted reward, averaged over the\n"
      "recordings. Learners (/learner): reps (the authors' episodic REPS, §4.1), bobyqa, subplex\n"
      "(NLopt local) and crs2 (NLopt global). -j N rolls out N samples in parallel (REPS).\n"
      "DIR (default /output_dir, else runs/learn_<config name>) receives config.resolved.json,\n"
      "epochs/ (REPS: every epoch's samples, rewards, mean and covariance) or evaluations.csv,\n"
      "lut_row.csv (n, Ts, θ: the format of the data pack's model/ThetaMdl_LUT.csv) and\n"
      "result.json, each written atomically. A killed REPS run resumes from its last complete\n"
      "epoch when started again with the same config and DIR.\n"
      "--all learns the whole LUT (configs/learn/linear_com_n{4,7}_ts{10,15,20,25}.json; --set\n"
      "applies to each) into DIR (default runs/learn_lut) and writes ThetaMdl_LUT.csv and\n"
      "report.{md,csv}: per row the parameters and the open-loop lower-corner RMSE of ours and of\n"
      "the authors' LUT on every mesh recording of the validation session valid_2021_05_27 (never\n"
      "used for fitting), beside the no-model baseline's RMSE (each lower corner rigid with its upper\n"
      "corner) and the row's skill 1 - RMSE / baseline per recording and pooled.\n"
      "--all --report writes the report of the rows finished so far, learning nothing.\n"
      "--per-recording is the authors' own procedure: one run per recording (DIR/per_recording/),\n"
      "then the REPS-weighted mean (ε 0.5, rewards clipped at −1200) of the learned θ.\n"
      "/parameters/free names the parameters to learn (the others stay fixed), and\n"
      "/validation_recordings are replayed with the initial and the learned θ (result.json).\n",
      {kSetFlag,
       {"-j", "N", "N samples rolled out in parallel (REPS)", false, {"--jobs"}},
       {"--out", "DIR", "the learning folder (default /output_dir, else runs/learn_<config name>)"},
       {"--per-recording", "", "the authors' procedure: one run per recording, then the REPS-weighted mean"},
       {"--all", "", "the whole LUT (configs/learn/linear_com_n{4,7}_ts{10,15,20,25}.json)"},
       {"--report", "", "with --all: the report of the rows finished so far, learning nothing"},
       {"--quiet", "", "print nothing", false, {"-q"}}},
      ""};
  return spec;
}

int LearnModelCommand(const ParsedArgs& args) {
  const std::vector<std::string>& positional = args.positional();
  const std::vector<std::string> sets = args.All("--set");
  const std::string out = args.Get("--out");
  const int threads = JobsArg(args);
  const bool all = args.Has("--all"), quiet = args.Has("--quiet"), per_recording = args.Has("--per-recording"),
             report_only = args.Has("--report");
  if (all) {
    if (!positional.empty()) throw InputError("clothmpc learn model --all takes no CONFIG; see --help");
    return LearnAll(sets, out, threads, quiet, report_only);
  }
  if (positional.size() != 1) throw InputError("clothmpc learn model takes exactly one CONFIG (or --all); see --help");
  const Problem p = LoadProblem(positional[0], sets, out);
  if (per_recording) {
    LearnPerRecording(p, threads, quiet);
  } else {
    Learn(p, threads, quiet);
  }
  return 0;
}

}  // namespace clothmpc::app
