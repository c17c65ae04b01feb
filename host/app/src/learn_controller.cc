// `clothmpc learn controller CONFIG` and `--all [FOLDER]`: the authors' controller learning
// (docs/method.md §4.3, paper Sec. V-B). Every rollout is one closed-loop experiment run as its
// own `clothmpc run` process (a solver that crashes or hangs costs one rollout, not the
// learning run), scored by RwdE = −KPI1 [mm] or RwdET = −(KPI1 + TOV).

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <random>
#include <sstream>
#include <thread>

#include "clothmpc/common/atomic_file.h"
#include "clothmpc/common/csv.h"
#include "clothmpc/common/error.h"
#include "clothmpc/common/paths.h"
#include "clothmpc/learn/controller_weights.h"
#include "clothmpc/learn/reps.h"
#include "clothmpc/learn/thread_pool.h"
#include "clothmpc/runner/experiment.h"
#include "child_process.h"
#include "commands.h"
#include "learn_util.h"

extern char** environ;

namespace clothmpc::app {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using Clock = std::chrono::steady_clock;
using learn::WeightStructure;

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

std::string JsonSet(const std::string& pointer, const json& value) { return pointer + "=" + value.dump(); }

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
  const json& c = cfg.doc.value;
  p.ts_s = c["controller"]["ts_s"].get<double>();
  p.horizon = c["controller"]["horizon_steps"].get<int>();
  p.trajectory = c["reference"].contains("trajectory") && c["reference"]["trajectory"].is_number_integer()
                     ? c["reference"]["trajectory"].get<int>() : 0;
  p.out = !out_flag.empty() ? fs::path(out_flag)
          : !v["output_dir"].get<std::string>().empty() ? fs::path(v["output_dir"].get<std::string>())
                                                         : fs::path("runs") / ("learn_ctrl_" + config_path.stem().string());
  return p;
}

// ---------------------------------------------------------------------------------------------
// Rollouts: `clothmpc run EXPERIMENT --set ... --out DIR --quiet` in a child process.
// ---------------------------------------------------------------------------------------------

struct RolloutResult {
  bool ok = false;
  double kpi1_m = NAN, kpi2_s = NAN;
  std::string error;  ///< why it failed (exit status, signal, time limit, stderr tail)
};

std::string TailOf(const fs::path& file, size_t max_bytes) {
  std::ifstream in(file, std::ios::binary);
  std::string s((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (s.size() > max_bytes) s = s.substr(s.size() - max_bytes);
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r')) s.pop_back();
  return s;
}

class Rollouts {
 public:
  // Rollouts exec /proc/self/exe (SpawnSelf); ThisExecutable() throws when it does not resolve.
  Rollouts(const CtrlProblem& p, double time_limit_s) : p_(p), time_limit_s_(time_limit_s) { ThisExecutable(); }

  RolloutResult Run(const Eigen::VectorXd& theta, const fs::path& dir) const {
    std::error_code ec;
    fs::remove_all(dir, ec);
    fs::create_directories(dir.parent_path(), ec);
    std::vector<std::string> args = {"clothmpc", "run", p_.experiment.string()};
    std::vector<std::string> sets = p_.sets;
    for (const std::string& s : WeightSets(p_, theta)) sets.push_back(s);
    for (const std::string& s : sets) {
      args.push_back("--set");
      args.push_back(s);
    }
    for (const char* a : {"--out", dir.c_str(), "--quiet"}) args.emplace_back(a);
    const fs::path err = dir.string() + ".stderr";
    RolloutResult r;
    pid_t pid = 0;
    try {
      // The rollout dies with this run (SpawnSelf): a resume after SIGKILL must not read the
      // kpis.json of an orphaned rollout of the killed run in this worker's folder.
      pid = SpawnSelf(args, err);
    } catch (const RuntimeError& e) {
      r.error = std::string("cannot start a rollout: ") + e.what();
      return r;
    }
    int status = 0;
    const Clock::time_point t0 = Clock::now();
    bool killed = false;
    for (;;) {
      const pid_t w = ::waitpid(pid, &status, WNOHANG);
      if (w == pid) break;
      if (!killed && std::chrono::duration<double>(Clock::now() - t0).count() > time_limit_s_) {
        ::kill(pid, SIGKILL);
        killed = true;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    if (killed) {
      r.error = "killed after the rollout time limit of " + Num(time_limit_s_, "%g") + " s";
    } else if (WIFSIGNALED(status)) {
      r.error = "crashed with signal " + std::to_string(WTERMSIG(status)) + ": " + TailOf(err, 400);
    } else if (WEXITSTATUS(status) != 0) {
      r.error = "exit status " + std::to_string(WEXITSTATUS(status)) + ": " + TailOf(err, 400);
    } else {
      try {
        std::ifstream in(dir / "kpis.json");
        const json k = json::parse(in);
        r.kpi1_m = k.at("kpi1_m").get<double>();
        r.kpi2_s = k.at("kpi2_s").get<double>();
        r.ok = std::isfinite(r.kpi1_m);
        if (!r.ok) r.error = "KPI1 is not finite";
      } catch (const std::exception& e) {
        r.error = std::string("no readable kpis.json: ") + e.what();
      }
    }
    return r;
  }

  /// RwdE = −KPI1 [mm]; RwdET adds TOV = max(τ̄/Ts − 1, 0) (docs/method.md §2.2, §4.3).
  double Reward(const RolloutResult& r) const {
    if (!r.ok) return -std::numeric_limits<double>::infinity();
    double reward = -1000.0 * r.kpi1_m;
    if (p_.reward_time) reward -= std::max(r.kpi2_s / p_.ts_s - 1.0, 0.0);
    return reward;
  }

 private:
  const CtrlProblem& p_;
  double time_limit_s_;
};

// ---------------------------------------------------------------------------------------------
// Learners.
// ---------------------------------------------------------------------------------------------

struct CtrlOutcome {
  Eigen::VectorXd theta;  ///< the learned θ (REPS: the last mean; greedy: the lowest good r)
  long rollouts = 0, failed = 0;
  int epochs = 0;
  double wall_s = 0;
  std::string last_failure;
};

CtrlOutcome LearnReps(const CtrlProblem& p, const Rollouts& ro, int threads, bool quiet) {
  const json& v = p.doc.value;
  learn::RepsOptions o;
  o.samples = v["samples"].get<int>();
  o.epochs = v["epochs"].get<int>();
  o.epsilon = v["reps"]["epsilon"].get<double>();
  o.min_reward = v["reps"]["min_reward"].get<double>();
  o.extra_exploration = v["reps"]["extra_exploration"].get<bool>();
  o.reuse_samples = v["reps"]["reuse_samples"].get<bool>();
  o.evaluate_mean = v["reps"]["evaluate_mean"].get<bool>();
  o.seed = v["seed"].get<uint64_t>();
  o.threads = threads;
  o.checkpoint_dir = p.out / "epochs";
  o.progress = quiet ? nullptr : &std::cerr;
  o.progress_in_place = ::isatty(2) != 0;
  o.label = p.config_path.stem().string();
  const WeightStructure s = p.structure;
  o.project = [s](const Eigen::VectorXd& th) { return learn::NormaliseWeights(s, th); };
  std::mutex mutex;
  CtrlOutcome out;
  const learn::RewardFunction reward = [&](const Eigen::VectorXd& th, int worker) {
    const RolloutResult r = ro.Run(th, p.out / "rollouts" / ("w" + std::to_string(worker)));
    if (!r.ok) {
      std::lock_guard<std::mutex> lock(mutex);
      ++out.failed;
      out.last_failure = r.error;
    }
    return ro.Reward(r);
  };
  const Clock::time_point t0 = Clock::now();
  learn::RepsResult res;
  try {
    res = learn::RunReps(learn::NormaliseWeights(s, p.mean0), p.variance0.asDiagonal().toDenseMatrix(), reward,
                         [s](const Eigen::VectorXd& th) { return learn::FeasibleWeights(s, th); }, o);
  } catch (const RuntimeError& e) {
    // Say why the rollouts scored nothing, not only that they did.
    throw RuntimeError(std::string(e.what()) + (out.failed > 0 ? " (" + std::to_string(out.failed) +
                                                                   " rollouts failed; the last: " + out.last_failure + ")" : ""));
  }
  out.theta = res.mean;
  out.rollouts = res.rollouts;
  out.epochs = res.epochs.empty() ? 0 : res.epochs.back().epoch;
  out.wall_s = std::chrono::duration<double>(Clock::now() - t0).count();
  return out;
}

// Exps5 (`learning_tuning.m`): q = 1, r searched between bounds that tighten. A sample that
// improves on the best moves the upper bound to shrink·r; one that fails or is worse at a
// smaller r than the best moves the lower bound up to it. What is left is the lowest stable
// R/Q. Every epoch is written to greedy.csv, which a restarted run continues from.
CtrlOutcome LearnGreedy(const CtrlProblem& p, const Rollouts& ro, int threads, bool quiet) {
  const json& v = p.doc.value;
  const int epochs = v["epochs"].get<int>(), m = v["samples"].get<int>();
  const double shrink = v["greedy"]["shrink"].get<double>();
  const uint64_t seed = v["seed"].get<uint64_t>();
  double lo = v["greedy"]["r_lower"].get<double>(), hi = v["greedy"]["r_upper"].get<double>();
  CtrlOutcome out;
  const Clock::time_point t0 = Clock::now();
  const fs::path file = p.out / "greedy.csv";
  std::string csv = "epoch,sample,r,reward,r_lower,r_upper,best_r,best_reward\n";
  double best_r = hi, best = -std::numeric_limits<double>::infinity();
  int first = 0;
  std::error_code ec;
  if (fs::exists(file, ec)) {
    CsvOptions co;
    co.has_header = true;
    co.expected_cols = 8;
    co.allow_nan = true;
    const NumericTable t = ReadNumericCsv(file, co);
    if (!t.rows.empty()) {
      const std::vector<double>& last = t.rows.back();
      first = static_cast<int>(last[0]) + 1;
      lo = last[4], hi = last[5], best_r = last[6], best = last[7];
      if (!std::isfinite(best)) best = -std::numeric_limits<double>::infinity();
      std::ifstream in(file);
      csv.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
      out.rollouts = static_cast<long>(t.rows.size());
    }
  }
  learn::ThreadPool pool(threads);
  for (int e = first; e <= epochs; ++e) {
    // Epoch 0 scores the upper bound alone: the first "best".
    std::vector<double> rs;
    if (e == 0) {
      rs.push_back(hi);
    } else {
      std::seed_seq seq{seed, static_cast<uint64_t>(e)};
      std::mt19937_64 rng(seq);
      std::uniform_real_distribution<double> uniform(lo, hi);
      for (int i = 0; i < m; ++i) rs.push_back(uniform(rng));
    }
    std::vector<double> rewards(rs.size());
    std::mutex mutex;
    pool.ForEach(static_cast<int>(rs.size()), [&](int i, int worker) {
      const RolloutResult r = ro.Run(Eigen::Vector2d(1.0, rs[static_cast<size_t>(i)]),
                                     p.out / "rollouts" / ("w" + std::to_string(worker)));
      rewards[static_cast<size_t>(i)] = ro.Reward(r);
      if (!r.ok) {
        std::lock_guard<std::mutex> lock(mutex);
        ++out.failed;
        out.last_failure = r.error;
      }
    });
    out.rollouts += static_cast<long>(rs.size());
    // Smallest r first, so an improvement below a failure cannot be undone by it.
    std::vector<size_t> order(rs.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return rs[a] < rs[b]; });
    for (size_t i : order) {
      if (rewards[i] > best) {
        best = rewards[i];
        best_r = rs[i];
        hi = std::min(hi, shrink * rs[i]);
      }
    }
    for (size_t i : order) {
      if (rs[i] < best_r && !(rewards[i] >= best)) lo = std::max(lo, rs[i]);
    }
    for (size_t i = 0; i < rs.size(); ++i) {
      // %.17g: a resumed run restarts from these numbers exactly.
      csv += std::to_string(e) + "," + std::to_string(i) + "," + Num(rs[i], "%.17g") + "," + Num(rewards[i], "%.17g") + "," +
             Num(lo, "%.17g") + "," + Num(hi, "%.17g") + "," + Num(best_r, "%.17g") + "," + Num(best, "%.17g") + "\n";
    }
    WriteFileAtomically(file, csv);
    if (!quiet) {
      std::fprintf(stderr, "%s epoch %d/%d  r in [%.5g, %.5g]  best r %.5g  reward %.5g\n", p.config_path.stem().c_str(), e,
                   epochs, lo, hi, best_r, best);
    }
  }
  out.theta = Eigen::Vector2d(1.0, best_r);
  out.epochs = epochs;
  out.wall_s = std::chrono::duration<double>(Clock::now() - t0).count();
  return out;
}

json AxisJson(const Eigen::Vector3d& v) { return json::array({v[0], v[1], v[2]}); }

// One learning run: learn, re-simulate the result (kept as final_run/), write
// config.learned.json (the experiment with the learned weights) and result.json.
json LearnOne(const CtrlProblem& p, int threads, bool quiet) {
  json resolved = p.doc.value;
  resolved["experiment"] = p.experiment.string();  // the file the rollouts ran
  CheckOrWriteResolvedConfig(resolved, p.out);
  const Rollouts ro(p, p.doc.value["rollout_time_limit_s"].get<double>());
  const CtrlOutcome o = p.greedy ? LearnGreedy(p, ro, threads, quiet) : LearnReps(p, ro, threads, quiet);
  const RolloutResult final_run = ro.Run(o.theta, p.out / "final_run");
  std::error_code ec;
  fs::remove_all(p.out / "rollouts", ec);  // scratch folders of the workers
  const learn::AxisWeights w = learn::WeightsFromTheta(p.structure, o.theta);
  // Relative to the output folder, so the pair can be moved together.
  const fs::path exp_abs = fs::absolute(p.experiment).lexically_normal();
  const fs::path exp_rel = exp_abs.lexically_relative(fs::absolute(p.out).lexically_normal());
  json learned = {{"extends", exp_rel.empty() ? exp_abs.string() : exp_rel.string()},
                  {"description", "The experiment with the controller weights learned by clothmpc learn controller " +
                                      p.config_path.string()}};
  std::vector<std::string> all = p.sets;
  for (const std::string& s : WeightSets(p, o.theta)) all.push_back(s);
  for (const std::string& s : all) {
    const size_t eq = s.find('=');
    learned[json::json_pointer(s.substr(0, eq))] = json::parse(s.substr(eq + 1));
  }
  WriteFileAtomically(p.out / "config.learned.json", learned.dump(2) + "\n");
  json theta = json::object();
  const std::vector<std::string> names = learn::WeightParamNames(p.structure);
  for (size_t i = 0; i < names.size(); ++i) theta[names[i]] = o.theta[static_cast<Eigen::Index>(i)];
  const json result = {
      {"config", p.config_path.string()}, {"learner", p.greedy ? "greedy" : "reps"},
      {"structure", learn::WeightStructureName(p.structure)}, {"reward", p.reward_time ? "RwdET" : "RwdE"},
      {"q_mode", p.adaptive ? "adaptive" : "constant"}, {"penalty", p.du ? "du" : "u"},
      {"trajectory", p.trajectory}, {"ts_s", p.ts_s}, {"horizon_steps", p.horizon},
      {"theta", theta}, {"q", AxisJson(w.q)}, {"r", AxisJson(w.r)},
      {"r_over_q", AxisJson(w.r.cwiseQuotient(w.q))},
      {"kpi1_mm", final_run.ok ? json(1000.0 * final_run.kpi1_m) : json(nullptr)},
      {"tau_over_ts", final_run.ok ? json(final_run.kpi2_s / p.ts_s) : json(nullptr)},
      {"reward", final_run.ok ? json(ro.Reward(final_run)) : json(nullptr)},
      {"final_run_error", final_run.error},
      {"epochs", o.epochs}, {"rollouts", o.rollouts + 1}, {"failed_rollouts", o.failed},
      {"last_failure", o.last_failure}, {"wall_s", o.wall_s}};
  WriteFileAtomically(p.out / "result.json", result.dump(2) + "\n");
  if (!quiet) {
    std::fprintf(stderr, "%s: Q = (%.3g, %.3g, %.3g), R = (%.3g, %.3g, %.3g), KPI1 %.4f mm, tau/Ts %.3f, %ld rollouts in %.0f s -> %s\n",
                 p.config_path.stem().c_str(), w.q[0], w.q[1], w.q[2], w.r[0], w.r[1], w.r[2], 1000.0 * final_run.kpi1_m,
                 final_run.kpi2_s / p.ts_s, o.rollouts + 1, o.wall_s, p.out.c_str());
  }
  if (!final_run.ok) throw RuntimeError("the learned weights' closed-loop run failed: " + final_run.error);
  return result;
}

// ---------------------------------------------------------------------------------------------
// --all: every config of a folder, and the report beside the authors' LearntCtrl_Data.csv.
// ---------------------------------------------------------------------------------------------

struct AuthorsRow {
  bool found = false;
  Eigen::Vector3d q, r;
  double kpi1_mm = NAN, tau_over_ts = NAN;
  int epochs = 0;
};

// The authors' row of a result: Exps 3 (REPS) or 5 (greedy), LIN, deterministic, same
// trajectory, Ts, Hp, Du, Qa, reward (fRw 1 = RwdE, 3 = RwdET) and structure (Wgh).
AuthorsRow FindAuthorsRow(const NumericTable& t, const json& res) {
  AuthorsRow a;
  auto col = [&](const char* name) {
    const auto it = std::find(t.header.begin(), t.header.end(), name);
    if (it == t.header.end()) throw InputError(std::string("LearntCtrl_Data.csv: no column ") + name);
    return static_cast<size_t>(it - t.header.begin());
  };
  const int exps = res["learner"] == "greedy" ? 5 : 3;
  const int wgh = res["structure"] == "W1" ? 1 : res["structure"] == "W2" ? 2 : 3;
  for (const std::vector<double>& row : t.rows) {
    const bool match = row[col("Exps")] == exps && row[col("Sim")] == 0 && row[col("NTraj")] == res["trajectory"].get<int>() &&
                       std::abs(row[col("Ts")] - res["ts_s"].get<double>()) < 1e-9 && row[col("Hp")] == res["horizon_steps"].get<int>() &&
                       row[col("Du")] == (res["penalty"] == "du" ? 1 : 0) && row[col("Qa")] == (res["q_mode"] == "adaptive" ? 1 : 0) &&
                       row[col("fRw")] == (res["reward"] == "RwdET" ? 3 : 1) && row[col("Wgh")] == wgh && row[col("sD")] == 0;
    if (!match) continue;
    a.found = true;
    a.q = Eigen::Vector3d(row[col("Qx")], row[col("Qy")], row[col("Qz")]);
    a.r = Eigen::Vector3d(row[col("Rx")], row[col("Ry")], row[col("Rz")]);
    a.kpi1_mm = row[col("RMSE")];
    a.tau_over_ts = row[col("TOV")];
    a.epochs = static_cast<int>(row[col("nEps")]);
  }
  return a;
}

std::string Triple(const json& a) {
  return Num(a[0].get<double>(), "%.3f") + ", " + Num(a[1].get<double>(), "%.3f") + ", " + Num(a[2].get<double>(), "%.3f");
}
std::string Triple(const Eigen::Vector3d& a) { return Triple(AxisJson(a)); }

std::string Variant(const json& res) {
  return std::string(res["q_mode"] == "adaptive" ? "Qa" : "Qk") + "_" + (res["penalty"] == "du" ? "Du" : "u");
}

// The authors' ranking (docs/method.md §4.3): within every structure × reward group, constant Q
// with Δu is best, adaptive Q worse than constant, adaptive Q with u worst.
struct Ranking {
  int groups = 0, qk_du_best = 0, qa_worse = 0, qa_u_worst = 0;
};

Ranking Rank(const std::map<std::string, std::map<std::string, double>>& groups) {
  Ranking r;
  for (const auto& [name, v] : groups) {
    if (v.size() != 4) continue;
    ++r.groups;
    double best = 1e300, worst = -1e300;
    std::string best_v, worst_v;
    for (const auto& [variant, kpi] : v) {
      if (kpi < best) best = kpi, best_v = variant;
      if (kpi > worst) worst = kpi, worst_v = variant;
    }
    r.qk_du_best += best_v == "Qk_Du";
    r.qa_u_worst += worst_v == "Qa_u";
    r.qa_worse += std::min(v.at("Qa_u"), v.at("Qa_Du")) > std::max(v.at("Qk_u"), v.at("Qk_Du"));
  }
  return r;
}

int LearnControllerAll(const fs::path& folder, const std::vector<std::string>& sets, const std::string& out_flag, int threads,
                       bool quiet) {
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) throw InputError(folder.string() + ": no such folder of learn-controller configs");
  std::vector<fs::path> files;
  for (const fs::directory_entry& e : fs::directory_iterator(folder)) {
    if (e.path().extension() == ".json" && e.path().stem().string().rfind("base", 0) != 0) files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  if (files.empty()) throw InputError(folder.string() + ": no *.json learn-controller configs (base*.json are skipped)");
  const fs::path out = !out_flag.empty() ? fs::path(out_flag) : fs::path("runs") / ("learn_ctrl_" + folder.filename().string());
  // Every config is checked before the first rollout.
  std::vector<CtrlProblem> problems;
  for (const fs::path& f : files) problems.push_back(LoadCtrlProblem(f, sets, (out / f.stem()).string()));
  std::vector<json> results;
  std::vector<fs::path> done;
  std::vector<std::string> failures;
  const Clock::time_point t0 = Clock::now();
  for (size_t i = 0; i < problems.size(); ++i) {
    if (!quiet) std::fprintf(stderr, "[%zu/%zu] %s\n", i + 1, problems.size(), problems[i].config_path.c_str());
    // One config that cannot be learned does not stop the others; it is listed in the report.
    try {
      results.push_back(LearnOne(problems[i], threads, quiet));
      done.push_back(files[i]);
    } catch (const RuntimeError& e) {
      failures.push_back(files[i].stem().string() + ": " + e.what());
      std::fprintf(stderr, "%s: failed: %s\n", files[i].c_str(), e.what());
    }
  }
  files = done;
  const double wall_s = std::chrono::duration<double>(Clock::now() - t0).count();

  const fs::path data = DataDir();
  const fs::path authors_file = data / "model" / "LearntCtrl_Data.csv";
  NumericTable authors;
  const bool have_authors = !data.empty() && fs::is_regular_file(authors_file, ec);
  if (have_authors) {
    CsvOptions co;
    co.has_header = true;
    authors = ReadNumericCsv(authors_file, co);
  }
  std::ostringstream csv, md;
  csv << "config,learner,structure,reward,q_mode,penalty,ts_s,horizon_steps,epochs,rollouts,qx,qy,qz,rx,ry,rz,kpi1_mm,tau_over_ts,"
         "authors_epochs,authors_qx,authors_qy,authors_qz,authors_rx,authors_ry,authors_rz,authors_kpi1_mm,authors_tau_over_ts\n";
  md << "# Learned controller weights vs the authors' (clothmpc learn controller --all " << folder.string() << ")\n\n"
     << "Rollouts: closed-loop runs of each config's experiment; KPI1 is that of the learned weights re-simulated "
     << "(final_run/). Authors: `LearntCtrl_Data.csv` of the data pack"
     << (have_authors ? "" : " (not found: $CLOTHMPC_DATA or ../shared/data; the authors' columns are empty)")
     << ". Learning took " << Num(wall_s, "%.0f") << " s with -j " << threads << ".\n\n"
     << "| config | epochs | Q (x, y, z) | R (x, y, z) | KPI1 mm | τ̄/Ts | authors' epochs | authors' Q | authors' R | authors' KPI1 mm | authors' τ̄/Ts |\n"
     << "|---|---|---|---|---|---|---|---|---|---|---|\n";
  std::map<std::string, std::map<std::string, double>> ours, theirs;
  for (size_t i = 0; i < results.size(); ++i) {
    const json& r = results[i];
    const AuthorsRow a = have_authors ? FindAuthorsRow(authors, r) : AuthorsRow{};
    const std::string name = files[i].stem().string();
    csv << name << "," << r["learner"].get<std::string>() << "," << r["structure"].get<std::string>() << ","
        << r["reward"].get<std::string>() << "," << r["q_mode"].get<std::string>() << "," << r["penalty"].get<std::string>() << ","
        << Num(r["ts_s"].get<double>(), "%.10g") << "," << r["horizon_steps"].get<int>() << "," << r["epochs"].get<int>() << ","
        << r["rollouts"].get<long>();
    for (int k = 0; k < 3; ++k) csv << "," << Num(r["q"][k].get<double>());
    for (int k = 0; k < 3; ++k) csv << "," << Num(r["r"][k].get<double>());
    csv << "," << Num(r["kpi1_mm"].get<double>()) << "," << Num(r["tau_over_ts"].get<double>());
    if (a.found) {
      csv << "," << a.epochs;
      for (int k = 0; k < 3; ++k) csv << "," << Num(a.q[k]);
      for (int k = 0; k < 3; ++k) csv << "," << Num(a.r[k]);
      csv << "," << Num(a.kpi1_mm) << "," << Num(a.tau_over_ts) << "\n";
    } else {
      csv << ",,,,,,,,,\n";
    }
    md << "| " << name << " | " << r["epochs"].get<int>() << " | " << Triple(r["q"]) << " | " << Triple(r["r"]) << " | "
       << Num(r["kpi1_mm"].get<double>(), "%.4f") << " | " << Num(r["tau_over_ts"].get<double>(), "%.3f") << " | ";
    if (a.found) {
      md << a.epochs << " | " << Triple(a.q) << " | " << Triple(a.r) << " | " << Num(a.kpi1_mm, "%.4f") << " | "
         << Num(a.tau_over_ts, "%.3f") << " |\n";
    } else {
      md << "| | | | |\n";
    }
    const std::string group = r["structure"].get<std::string>() + "_" + r["reward"].get<std::string>();
    ours[group][Variant(r)] = r["kpi1_mm"].get<double>();
    if (a.found) theirs[group][Variant(r)] = a.kpi1_mm;
  }
  const Ranking ro = Rank(ours), ra = Rank(theirs);
  if (ro.groups > 0) {
    md << "\n## Ranking (docs/method.md §4.3: \"Qk + Δu is best in every group, and Qa is worst\")\n\n"
       << "Groups of four (Qk/Qa × u/Δu) per structure and reward.\n\n"
       << "| claim | ours | authors' |\n|---|---|---|\n"
       << "| constant Q with Δu has the lowest KPI1 | " << ro.qk_du_best << " of " << ro.groups << " | " << ra.qk_du_best << " of "
       << ra.groups << " |\n"
       << "| both adaptive-Q variants are worse than both constant-Q ones | " << ro.qa_worse << " of " << ro.groups << " | "
       << ra.qa_worse << " of " << ra.groups << " |\n"
       << "| adaptive Q with u is the worst | " << ro.qa_u_worst << " of " << ro.groups << " | " << ra.qa_u_worst << " of "
       << ra.groups << " |\n";
  }
  if (!failures.empty()) {
    md << "\n## Failed\n\n";
    for (const std::string& f : failures) md << "- " << f << "\n";
  }
  fs::create_directories(out, ec);
  WriteFileAtomically(out / "report.csv", csv.str());
  WriteFileAtomically(out / "report.md", md.str());
  if (!quiet) std::cerr << md.str();
  std::fprintf(stderr, "wrote %s and %s\n", (out / "report.md").c_str(), (out / "report.csv").c_str());
  return failures.empty() ? 0 : 1;
}

}  // namespace

const CommandSpec& LearnControllerSpec() {
  static const CommandSpec spec = {
      "learn controller",
      "learn the MPC weights in closed-loop simulation (REPS, greedy)",
      {{"CONFIG", {"--set", "-j", "--out", "--quiet"}, true}, {"--all [FOLDER]", {"--set", "-j", "--out", "--quiet"}, true}},
      "Learns the MPC weights in closed-loop simulation (docs/method.md §4.3): structure W1 [q, r],\n"
      "W2 [qx, qy, qz, r] or W3 [qx, qy, qz, κ] (R = Q 10^κ), reward RwdE (−KPI1 mm) or RwdET\n"
      "(−KPI1 − TOV), constant or adaptive Q, u or Δu penalty. Each rollout is `clothmpc run` of\n"
      "/experiment (with /set and the sample's weights) in its own process, -j N at once; a rollout\n"
      "that fails, crashes or passes /rollout_time_limit_s scores min_reward. /learner reps (Exps3)\n"
      "or greedy (Exps5: the lowest stable r at q = 1). DIR (default runs/learn_ctrl_<config name>)\n"
      "receives config.resolved.json, epochs/ (REPS) or greedy.csv, final_run/ (the learned\n"
      "weights re-simulated), config.learned.json (the experiment with them) and result.json; a\n"
      "killed run resumes. --all runs every FOLDER/*.json but base*.json (default\n"
      "configs/paper/learn_ctrl: the paper's 24) into DIR (default runs/learn_ctrl_<folder>) and\n"
      "writes report.{md,csv} beside the authors' LearntCtrl_Data.csv, with the ranking check.\n",
      {kSetFlag,
       {"-j", "N", "N rollouts at once, each a clothmpc run process", false, {"--jobs"}},
       {"--out", "DIR", "the learning folder (default runs/learn_ctrl_<config name>)"},
       {"--all", "", "every FOLDER/*.json but base*.json (default configs/paper/learn_ctrl)"},
       {"--quiet", "", "print nothing", false, {"-q"}}},
      ""};
  return spec;
}

int LearnControllerCommand(const ParsedArgs& args) {
  const std::vector<std::string>& positional = args.positional();
  const std::vector<std::string> sets = args.All("--set");
  const std::string out = args.Get("--out");
  const int threads = JobsArg(args);
  const bool quiet = args.Has("--quiet");
  if (args.Has("--all")) {
    if (positional.size() > 1) throw InputError("clothmpc learn controller --all takes at most one FOLDER; see --help");
    const fs::path folder = positional.size() == 1 ? fs::path(positional[0]) : ProjectDir() / "configs" / "paper" / "learn_ctrl";
    return LearnControllerAll(folder, sets, out, threads, quiet);
  }
  if (positional.size() != 1) throw InputError("clothmpc learn controller takes exactly one CONFIG (or --all [FOLDER]); see --help");
  const CtrlProblem p = LoadCtrlProblem(positional[0], sets, out);
  LearnOne(p, threads, quiet);
  return 0;
}

}  // namespace clothmpc::app
