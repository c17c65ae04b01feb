// `clothmpc learn controller`: the authors' controller learning (docs/method.md §4.3, paper
// Sec. V-B). Every rollout is one closed-loop experiment run as its own `clothmpc run` process (a
// solver that crashes or hangs costs one rollout, not the learning run), scored by RwdE = −KPI1 [mm]
// or RwdET = −(KPI1 + TOV).
#include "controller_problem.h"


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
#include "clothmpc/runner/child_process.h"
#include "util.h"

extern char** environ;

namespace clothmpc::learning::tuning {
namespace {

using Clock = std::chrono::steady_clock;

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
      pid = runner::SpawnSelf(args, err);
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


}  // namespace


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

}  // namespace clothmpc::learning::tuning
