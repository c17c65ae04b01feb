// The model learning's problem: the learning config (configs/learn/*.json) validated like the
// experiment configs, its recordings read and processed, the parameters to learn.
#include "model_problem.h"
#include "util.h"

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

namespace clothmpc::learning::identification {
namespace {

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
      "start": {"type": "string", "enum": ["state", "reset", "offset", "deviation"], "default": "state", "description": "what each window starts from (clothmpc replay --horizon-start)"}}},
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

Eigen::VectorXd Numbers(const json& a) {
  Eigen::VectorXd v(static_cast<Eigen::Index>(a.size()));
  for (size_t i = 0; i < a.size(); ++i) v[static_cast<Eigen::Index>(i)] = a[i].get<double>();
  return v;
}

// The learning config with the --set overrides, checked against the learning schema and the
// model plug-in's (the model's mesh is the run's n x n).
void ReadDocument(Problem& p, const std::vector<std::string>& sets) {
  config::Document& doc = p.cfg.doc;
  doc = config::Load(p.config_path);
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
}

// The model's parameters: scale, initial mean and variance, box, each one per parameter of the
// plug-in; the free subset the learner sees (the others stay at their initial value).
void ReadParameters(Problem& p) {
  config::Document& doc = p.cfg.doc;
  json& v = doc.value;
  std::vector<config::Issue> issues;
  // The model (also checks that it can be created at this step) and its parameter list.
  std::unique_ptr<loader::ModelComponent> model = runner::CreateModel(p.cfg, "/model", p.ts_s, p.model_entry, p.seed);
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
}

// The recordings, imported and brought to the model's grid once.
void ReadRecordings(Problem& p) {
  config::Document& doc = p.cfg.doc;
  json& v = doc.value;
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
}

}  // namespace

std::string RecordingName(const fs::path& path) {
  std::error_code ec;
  return fs::is_directory(path, ec) ? path.filename().string() : recording::PackRecordingName(path);
}

Problem LoadProblem(const fs::path& config_path, const std::vector<std::string>& sets, const std::string& out_flag) {
  Problem p;
  p.config_path = config_path;
  p.sets = sets;
  ReadDocument(p, sets);
  json& v = p.cfg.doc.value;
  p.n = v["n"].get<int>();
  p.ts_s = v["ts_s"].get<double>();
  p.seed = v["seed"].get<uint64_t>();
  p.model_entry = v["model"];
  p.horizon_objective = v["objective"] == "horizon";
  p.horizon.horizon_s = v["horizon"]["horizon_s"].get<double>();
  p.horizon.every_s = v["horizon"]["every_s"].get<double>();
  p.horizon.velocity = runner::ParseVelocityEstimate(v["horizon"]["velocity"].get<std::string>());
  p.horizon.start = runner::ParseHorizonStart(v["horizon"]["start"].get<std::string>());
  ReadParameters(p);
  ReadRecordings(p);
  p.out = !out_flag.empty() ? fs::path(out_flag)
          : !v["output_dir"].get<std::string>().empty() ? fs::path(v["output_dir"].get<std::string>())
                                                         : fs::path("runs") / ("learn_" + config_path.stem().string());
  return p;
}

}  // namespace clothmpc::learning::identification
