// The model learning runs: REPS or an NLopt learner over the rollouts' reward (docs/method.md
// §4.1, §4.2), the fitted config, the held-out validation, and the authors' per-recording procedure.
#include "model_problem.h"
#include "util.h"
#include "clothmpc/learning/model.h"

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

namespace clothmpc::learning::identification {
namespace {

using Clock = std::chrono::steady_clock;

// Pooled held-out scores of one θ: open loop and at the horizon, each beside its baseline.
struct ValidationSummary {
  double open_loop = 0, open_loop_rigid = 0;      // sums of per-recording RMSE [m]
  double open_loop_turning = 0;                   // sum of per-recording RMSE [m]
  double at_h2 = 0, rigid_at_h2 = 0, cv_at_h2 = 0, turning_at_h2 = 0;  // sums of per-recording MSE at the horizon [m^2]
  int recordings = 0, horizons = 0, beats_open_loop = 0, beats_at_h = 0;
  void Add(const runner::ReplayResult& r, const runner::HorizonResult* h) {
    ++recordings;
    open_loop += r.lower_corner_rmse_m;
    open_loop_rigid += r.rigid_lower_corner_rmse_m;
    open_loop_turning += r.turning_lower_corner_rmse_m;
    beats_open_loop += r.skill_vs_rigid > 0;
    if (h == nullptr) return;
    ++horizons;
    at_h2 += h->model.at_horizon_m * h->model.at_horizon_m;
    rigid_at_h2 += h->rigid.at_horizon_m * h->rigid.at_horizon_m;
    cv_at_h2 += h->constant_velocity.at_horizon_m * h->constant_velocity.at_horizon_m;
    turning_at_h2 += h->turning.at_horizon_m * h->turning.at_horizon_m;
    beats_at_h += h->skill_vs_rigid() > 0;
  }
  json Json() const {
    json j = {{"recordings", recordings},
              {"open_loop_mean_rmse_m", open_loop / recordings},
              {"open_loop_rigid_mean_rmse_m", open_loop_rigid / recordings},
              {"open_loop_skill_of_means", open_loop_rigid > 0 ? 1 - open_loop / open_loop_rigid : 0.0},
              {"open_loop_beats_rigid_on", beats_open_loop},
              {"open_loop_turning_rigid_mean_rmse_m", open_loop_turning / recordings},
              {"open_loop_skill_of_means_vs_turning_rigid", open_loop_turning > 0 ? 1 - open_loop / open_loop_turning : 0.0}};
    if (horizons > 0) {
      const double m = std::sqrt(at_h2 / horizons), r = std::sqrt(rigid_at_h2 / horizons), c = std::sqrt(cv_at_h2 / horizons);
      j["horizon_rms_m"] = m;
      j["horizon_rigid_rms_m"] = r;
      j["horizon_constant_velocity_rms_m"] = c;
      j["horizon_skill_vs_rigid"] = r > 0 ? 1 - m / r : 0.0;
      j["horizon_skill_vs_constant_velocity"] = c > 0 ? 1 - m / c : 0.0;
      const double turning = std::sqrt(turning_at_h2 / horizons);
      j["horizon_turning_rigid_rms_m"] = turning;
      j["horizon_skill_vs_turning_rigid"] = turning > 0 ? 1 - m / turning : 0.0;
      j["horizon_beats_rigid_on"] = beats_at_h;
    }
    return j;
  }
};


// The learned θ as a config that `clothmpc replay` and `clothmpc run` take: the model entry with
// every parameter written out (the linear COM's θ as its stiffness/damping vectors), the step,
// and in the description the command and the data that made it.
json FittedConfig(const Problem& p, const Eigen::VectorXd& theta, const std::string& learner, int threads) {
  json entry = p.model_entry;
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

// The search of one learning run: its θ (normalised), the rollouts it took and the learner's
// details for result.json.
struct Search {
  Eigen::VectorXd theta_norm;
  long rollouts = 0;
  json details;
};

// The authors' episodic REPS (§4.1): the learned θ is the final mean of the search distribution.
Search SearchReps(const Problem& p, const learn::RewardFunction& reward, int threads, bool quiet, bool in_place,
                  const char* label) {
  const json& v = p.cfg.doc.value;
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
  Search s;
  s.theta_norm = res.mean;  // the authors' learned θ is the final mean of the search distribution
  s.rollouts = res.rollouts;
  s.details = {{"epochs", res.epochs.size()}, {"resumed_from_epoch", res.resumed_from},
               {"best_sample_reward", res.best_reward},
               {"best_sample_theta_norm", std::vector<double>(res.best_theta.data(), res.best_theta.data() + res.best_theta.size())},
               {"final_covariance_diagonal", [&] {
                 // diagonal() is a strided view: copy it, its data() is the first column.
                 const Eigen::VectorXd d = res.cov.diagonal();
                 return std::vector<double>(d.data(), d.data() + d.size());
               }()},
               {"epochs_wall_s", [&] { double sum = 0; for (const auto& e : res.epochs) sum += e.elapsed_s; return sum; }()}};
  return s;
}

// An NLopt learner (bobyqa, subplex, crs2): the best θ evaluated; every evaluation written to
// evaluations.csv.
Search SearchNlopt(const Problem& p, const std::string& learner, const learn::RewardFunction& reward, bool quiet,
                   bool in_place, const char* label) {
  const json& v = p.cfg.doc.value;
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
  Search s;
  s.theta_norm = res.best_theta;
  s.rollouts = res.evaluations;
  s.details = {{"stop_reason", res.stop_reason}, {"evaluations_to_target", res.evaluations_to_target},
               {"seconds_to_target", res.seconds_to_target}};
  return s;
}

// Held-out recordings: the initial and the learned θ, so the fit's gain is visible, each beside
// the no-model baselines, open loop and at the horizon. Returns result.json's "validation" and
// adds the pooled scores to `details`.
json Validate(const Problem& p, Rollouts& rollouts, const Eigen::VectorXd& theta_norm, json& details) {
  json validation = json::array();
  if (p.validation.empty()) return validation;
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
                {"turning_lower_corner_rmse_m", after[i].turning_lower_corner_rmse_m},
                {"skill_vs_turning_learned", after[i].skill_vs_turning},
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
  return validation;
}

}  // namespace

Outcome Learn(const Problem& p, int threads, bool quiet) {
  const json& v = p.cfg.doc.value;
  const std::string learner = v["learner"];
  // REPS scores a whole epoch's samples at once (-j N samples in parallel); the NLopt learners
  // ask for one θ at a time, so -j N replays its recordings in parallel instead.
  const bool reps = learner == "reps";
  const int workers = reps ? threads : 1;
  Rollouts rollouts(p, workers, reps ? 1 : threads);
  CheckOrWriteResolvedConfig(p.cfg.doc.value, p.out);
  const learn::RewardFunction reward = [&](const Eigen::VectorXd& x, int w) { return rollouts.Reward(x, w); };
  const bool in_place = ::isatty(2) != 0;
  char label[64];
  std::snprintf(label, sizeof(label), "%s n%d Ts%.0fms", learner.c_str(), p.n, p.ts_s * 1e3);
  Outcome o;
  const Clock::time_point t0 = Clock::now();
  Search search = learner == "reps" ? SearchReps(p, reward, threads, quiet, in_place, label)
                                    : SearchNlopt(p, learner, reward, quiet, in_place, label);
  const Eigen::VectorXd& theta_norm = search.theta_norm;
  json& details = search.details;
  o.rollouts = search.rollouts;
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
  const json validation = Validate(p, rollouts, theta_norm, details);
  std::string row = std::to_string(p.n) + "," + Num(p.ts_s, "%.10g");
  for (Eigen::Index i = 0; i < o.theta.size(); ++i) row += "," + Num(o.theta[i]);
  WriteFileAtomically(p.out / "lut_row.csv", row + "\n");
  json theta = json::object();
  for (size_t i = 0; i < p.param_names.size(); ++i) theta[p.param_names[i]] = o.theta[static_cast<Eigen::Index>(i)];
  json result = {{"learner", learner}, {"model", p.model_entry["plugin"]}, {"n", p.n}, {"ts_s", p.ts_s},
                 {"theta", theta}, {"free", [&] {
                   std::vector<std::string> f;
                   for (Eigen::Index k : p.free) f.push_back(p.param_names[static_cast<size_t>(k)]);
                   return f;
                 }()}, {"theta_norm", std::vector<double>(theta_norm.data(), theta_norm.data() + theta_norm.size())},
                 {"reward_cm2", o.reward}, {"recordings", per}, {"validation", validation}, {"rollouts", o.rollouts},
                 {"rollout_meaning", "one θ replayed on every recording"}, {"wall_s", o.wall_s},
                 {"threads", threads}, {"parallel", reps ? "samples" : "recordings"}, {"details", details}};
  WriteFileAtomically(p.out / "result.json", result.dump(2) + "\n");
  WriteFileAtomically(p.out / "fitted.json", FittedConfig(p, o.theta, learner, threads).dump(2) + "\n");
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
                       {"model", p.model_entry["plugin"]}, {"n", p.n}, {"ts_s", p.ts_s}, {"theta", theta},
                       {"reward_cm2", o.reward}, {"recordings", per}, {"validation", validation}, {"per_recording_runs", runs},
                       {"rollouts", o.rollouts}, {"wall_s", o.wall_s}};
  WriteFileAtomically(p.out / "result.json", result.dump(2) + "\n");
  if (!quiet) std::printf("per-recording runs combined: reward %.5g cm^2 over %zu recordings -> %s\n", o.reward, replays.size(), p.out.c_str());
  return o;
}

}  // namespace clothmpc::learning::identification

namespace clothmpc::learning {

void LearnModel(const std::filesystem::path& config, const std::vector<std::string>& sets, const std::string& out_flag,
                int threads, bool quiet, bool per_recording) {
  const identification::Problem p = identification::LoadProblem(config, sets, out_flag);
  if (per_recording) {
    identification::LearnPerRecording(p, threads, quiet);
  } else {
    identification::Learn(p, threads, quiet);
  }
}

}  // namespace clothmpc::learning
