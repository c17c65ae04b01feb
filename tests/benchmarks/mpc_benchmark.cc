// bench_mpc: the time of ONE MPC solve (mpc::Controller::Prepare + the solver plug-in's solve +
// Accept) on the requests of the paper's closed loop, for every solver plug-in x COM size n x
// horizon Hp x rigid link on/off x warm/cold start.
//
// The requests are recorded once per n from the default closed loop (configs/sim_lin.json:
// traj 6, n 4, Ts 20 ms, Hp 25, rigid link; n 7 is configs/paper/sim_lin_traj6.json with
// /com/n_rows = /som/n_rows = 7 and the authors' LUT from the data pack; n 10 the same with
// n_rows 10 and the LUT's n 7 row, Ts 20 ms, written out: the LUT has no n 10 row; "n:7-ts10"
// is the n 7 loop at Ts 10 ms with the LUT's row of that Ts; "n:10-ts10" the n 10 loop with
// that row written out, recorded at Hp 50) with RunOptions::record_requests.
// The n 7 loop at Ts 20 ms does not work (its increments sit at the 5 cm box and flip sign on
// half the steps, KPI1 28 mm against 2.3 at Ts 10 ms), nor does n 10 at Ts 20 ms (KPI1 0.47 m; at Ts 10 ms
// and Hp 50 it tracks, KPI1 10.2 mm): those rows
// time solves of a loop that fails (docs/results.md, "Speed of the MPC solve"). Each configuration replays 400 consecutive requests (steps
// kFirst..kFirst+399, cycling) with the reference window rebuilt for its Hp
// (reference::Window), one request per benchmark iteration:
//  - warm: the controller keeps its warm start (the previous solution shifted) and the solver
//    instance whatever it keeps between solves;
//  - cold: WarmStart::kReference and ResetWarmStart() before each solve (the authors' guess).
//    The solver instance is the same for every solve (solver/sqp keeps its last multipliers
//    and active set unless active_set_warm_start is false: see the "sqp-nomem" rows).
// Google Benchmark's Time/CPU columns are the mean per solve; the counters give the median
// of the per-solve CPU time (process CPU clock, so helper threads of a solver count) and
// wall time, the median wall time inside the solver plug-in alone (its solve_time_s), the 90th
// percentile, failures (not OPTIMAL/ACCEPTABLE) and the mean iteration count. Each configuration is primed with up to 20 untimed solves (0.2 s at most). MinTime
// bounds each configuration (CLOTHMPC_BENCH_MIN_TIME_S, default 1 s), so a slow solver (Ipopt
// beyond Hp 15, NLopt beyond Hp 10: down to 1 solve of 2-3.5 s at Hp 50) runs fewer than 400
// requests: the "solves" counter says how many the median is over.
//
//   bench_mpc --benchmark_filter='solver:sqp/n:4/hp:25/link:on'
//   CLOTHMPC_BENCH_SOLVER='{"plugin": "solver/sqp", "tol": 1e-6}' bench_mpc --benchmark_filter='solver:custom/'
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <nlohmann/json.hpp>

#include "clothmpc/loader/components.h"
#include "clothmpc/mpc/controller.h"
#include "clothmpc/reference/trajectory.h"
#include "clothmpc/runner/closed_loop.h"
#include "clothmpc/runner/experiment.h"
#include "../integration/test_models.h"

namespace clothmpc {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// The replayed window of the closed loop (699 requests for traj 6 at Ts 20 ms).
constexpr int kFirst = 150;
constexpr int kCount = 400;

double ProcessCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// One closed loop run, kept for every configuration of its n.
struct Recording {
  std::unique_ptr<runner::Experiment> ex;
  mpc::LinearModel com;
  std::vector<mpc::PlanRequest> requests;
};

// The --set overrides of configs/paper/sim_lin_traj6.json for the recorded loop of n and Ts.
std::vector<std::string> LoopOverrides(int n, int ts_ms) {
  // n 10 at Ts 10 ms: the n 7 row written out, recorded at Hp 50, where it tracks (KPI1 10.2 mm,
  // 0 failures, 1 SQP iteration per solve); at the config's Hp 25 the same loop fails (KPI1
  // 0.45 m, 60 failed solves).
  if (n == 10 && ts_ms == 10) return testing::N10LoopOverrides();
  std::vector<std::string> overrides;
  // Ts 10 ms: the same loop at the LUT's row of that Ts (n 7: a loop that tracks, KPI1 2.3 mm,
  // where the Ts 20 ms row's saturates the box every step: docs/results.md).
  if (ts_ms != 20) overrides.push_back("/controller/ts_s=" + std::to_string(ts_ms / 1000.0));
  for (const char* model : {"/com", "/som"}) {
    overrides.push_back(std::string(model) + "/n_rows=" + std::to_string(n));
    if (n != 10) continue;
    // The LUT has rows for n 4 and 7 only (docs/method.md §1.8): n 10 at Ts 20 ms takes the n 7
    // row of that Ts, written out.
    overrides.push_back(std::string(model) +
                        "/stiffness_n_per_m=[-33.7226490079406,-61.250953266567,-112.666988350644]");
    overrides.push_back(std::string(model) +
                        "/damping_n_s_per_m=[-1.30517830699542,-1.57344986235728,-2.37441170020562]");
    overrides.push_back(std::string(model) + "/delta_l0z_m=0.241072613515986");
  }
  return overrides;
}

const Recording& Record(int n, int ts_ms) {
  static std::map<std::pair<int, int>, std::unique_ptr<Recording>> cache;
  auto found = cache.find({n, ts_ms});
  if (found != cache.end()) return *found->second;
  const fs::path configs = fs::path(CLOTHMPC_SOURCE_DIR) / "configs";
  const std::vector<std::string> overrides = LoopOverrides(n, ts_ms);
  runner::ValidatedConfig cfg =
      n == 4 && ts_ms == 20 ? runner::LoadAndValidate(configs / "sim_lin.json", {})
                            : runner::LoadAndValidate(configs / "paper" / "sim_lin_traj6.json", overrides);
  auto rec = std::make_unique<Recording>();
  rec->ex = runner::Build(std::move(cfg));
  runner::RunOptions options;
  options.record_requests = &rec->requests;
  std::fprintf(stderr, "recording the closed loop of n %d, Ts %d ms with %s ...\n", n, ts_ms,
               rec->ex->cfg.doc.value["solver"]["plugin"].get<std::string>().c_str());
  runner::RunClosedLoop(*rec->ex, options);
  // The COM's matrices at the state the loop started from (they do not depend on it).
  const loader::ModelComponent::Linear lin = rec->ex->com->GetLinear();
  rec->com.A = lin.A;
  rec->com.B = lin.B;
  rec->com.C = lin.C;
  rec->com.f = lin.f;
  rec->com.ts_s = lin.ts_s > 0 ? lin.ts_s : rec->ex->ts_s;
  rec->com.n_rows = rec->ex->com->n_rows();
  rec->com.n_cols = rec->ex->com->n_cols();
  if (static_cast<int>(rec->requests.size()) < kFirst + kCount) {
    throw std::runtime_error("the closed loop made " + std::to_string(rec->requests.size()) +
                             " requests; the benchmark replays " + std::to_string(kCount) +
                             " from " + std::to_string(kFirst));
  }
  return *cache.emplace(std::make_pair(n, ts_ms), std::move(rec)).first->second;
}

const loader::Registry& Plugins() {
  static const loader::Registry registry = [] {
    loader::Registry r;
    r.Scan(loader::SearchPath());
    return r;
  }();
  return registry;
}

struct Case {
  std::string solver;  // row label
  json entry;          // component entry
  std::string plugin_file;  ///< load the plug-in from this file, not from the plug-in folder
  int n = 4;
  int ts_ms = 20;  ///< the recorded loop's Ts (and LUT row); 20 is left out of the name
  int hp = 25;
  bool link = true;
  bool warm = true;
  std::string Name() const {
    return "mpc/solver:" + solver + "/n:" + std::to_string(n) + (ts_ms == 20 ? "" : "-ts" + std::to_string(ts_ms)) +
           "/hp:" + std::to_string(hp) +
           "/link:" + (link ? "on" : "off") + "/" + (warm ? "warm" : "cold");
  }
};

// The state one configuration keeps across Google Benchmark's runs of it.
struct Replay {
  std::unique_ptr<mpc::Controller> controller;
  std::unique_ptr<loader::SolverComponent> solver;
  std::vector<mpc::PlanRequest> requests;
  size_t next = 0;
  bool primed = false;
  Eigen::VectorXd w, lambda;
};

Replay& Setup(const Case& c) {
  static std::map<std::string, std::unique_ptr<Replay>> cache;
  auto found = cache.find(c.Name());
  if (found != cache.end()) return *found->second;
  const Recording& rec = Record(c.n, c.ts_ms);
  auto r = std::make_unique<Replay>();
  mpc::ProblemOptions options = rec.ex->problem_options;
  options.horizon_steps = c.hp;
  options.link = c.link ? mpc::Link::kEquality : mpc::Link::kOff;
  r->controller = std::make_unique<mpc::Controller>(
      rec.com, options, c.warm ? mpc::WarmStart::kShifted : mpc::WarmStart::kReference);
  json context = rec.ex->context;
  context["role"] = "solver";
  r->solver = c.plugin_file.empty()
                  ? loader::Create<loader::SolverComponent>(Plugins(), CLOTHMPC_KIND_SOLVER, c.entry, context)
                  : std::make_unique<loader::SolverComponent>(loader::LoadPluginFile(c.plugin_file),
                                                             c.entry, context);
  for (int k = kFirst; k < kFirst + kCount; ++k) {
    mpc::PlanRequest req = rec.requests[static_cast<size_t>(k)];
    req.window_W = reference::Window(rec.ex->trajectory, req.step + rec.ex->lead, c.hp + 1);
    r->requests.push_back(std::move(req));
  }
  r->w.resize(6 * c.hp);
  r->lambda.resize(std::max(1, r->controller->problem().num_constraints()));
  return *cache.emplace(c.Name(), std::move(r)).first->second;
}

// Solves the configuration's next request (Prepare + solve + Accept); returns the solver's
// iteration count, the wall time inside the solver plug-in (clothmpc_solution::solve_time_s)
// and whether the solution was usable.
bool SolveNext(Replay& r, const Case& c, int* iterations, double* solver_s) {
  if (r.next == 0 && c.warm) r.controller->ResetWarmStart();  // wrapped around
  const mpc::PlanRequest& req = r.requests[r.next];
  r.next = (r.next + 1) % r.requests.size();
  if (!c.warm) r.controller->ResetWarmStart();
  const clothmpc_problem problem = r.controller->Prepare(req, 0.0);
  clothmpc_solution sol{};
  sol.struct_size = sizeof(sol);
  sol.w = r.w.data();
  sol.multipliers = problem.num_constraints > 0 ? r.lambda.data() : nullptr;
  r.solver->Solve(problem, sol);
  const bool usable =
      (sol.status == CLOTHMPC_SOLVE_OPTIMAL || sol.status == CLOTHMPC_SOLVE_ACCEPTABLE) &&
      r.w.allFinite();
  if (usable) {
    benchmark::DoNotOptimize(r.controller->Accept(r.w.data()));
  } else {
    r.controller->ResetWarmStart();
  }
  *iterations = sol.iterations;
  *solver_s = sol.solve_time_s;
  return usable;
}

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double at = p * static_cast<double>(v.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(at));
  const size_t hi = std::min(v.size() - 1, lo + 1);
  return v[lo] + (at - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

void RunCase(benchmark::State& state, const Case& c) {
  Replay* replay = nullptr;
  try {
    replay = &Setup(c);
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());
    return;
  }
  Replay& r = *replay;
  if (!r.primed) {
    // Untimed: the first solves of a configuration (and of the process, right after the
    // recorded closed loop) run measurably slower (caches, allocator, clock). Up to 20 solves
    // or 0.2 s, so that a slow solver is not primed for minutes.
    const auto t0 = std::chrono::steady_clock::now();
    int it = 0;
    double solver_s = 0.0;
    for (int k = 0;
         k < 20 && std::chrono::steady_clock::now() - t0 < std::chrono::milliseconds(200); ++k) {
      SolveNext(r, c, &it, &solver_s);
    }
    r.primed = true;
  }
  std::vector<double> cpu, wall, solver;
  double iterations = 0;
  int failures = 0;
  for (auto _ : state) {
    int it = 0;
    double solver_s = 0.0;
    const double cpu0 = ProcessCpuSeconds();
    const auto wall0 = std::chrono::steady_clock::now();
    failures += SolveNext(r, c, &it, &solver_s) ? 0 : 1;
    const auto wall1 = std::chrono::steady_clock::now();
    cpu.push_back(ProcessCpuSeconds() - cpu0);
    wall.push_back(std::chrono::duration<double>(wall1 - wall0).count());
    solver.push_back(solver_s);
    iterations += it;
  }
  const double solves = static_cast<double>(cpu.size());
  state.counters["median_cpu_ms"] = 1e3 * Percentile(cpu, 0.5);
  state.counters["median_wall_ms"] = 1e3 * Percentile(wall, 0.5);
  // The part inside the plug-in (the rest: the host's Prepare, which updates the condensed
  // problem for the request, and Accept).
  state.counters["median_solver_wall_ms"] = 1e3 * Percentile(solver, 0.5);
  state.counters["p90_cpu_ms"] = 1e3 * Percentile(cpu, 0.9);
  state.counters["solves"] = solves;
  state.counters["failures"] = failures;
  state.counters["mean_iter"] = solves > 0 ? iterations / solves : 0.0;
}

std::vector<Case> Cases() {
  struct Solver {
    std::string label;
    json entry;
    std::string plugin_file;
  };
  std::vector<Solver> solvers = {
      {"sqp", {{"plugin", "solver/sqp"}}, ""},
#ifdef CLOTHMPC_SOLVER_SQP_NATIVE_PATH
      // solver/sqp with its kernels built for this processor (AVX2 + FMA; CLOTHMPC_SIMD), on the
      // same requests in the same process as the configured build above.
      {"sqp-native", {{"plugin", "solver/sqp"}}, CLOTHMPC_SOLVER_SQP_NATIVE_PATH},
#endif
      {"sqp-nomem", {{"plugin", "solver/sqp"}, {"active_set_warm_start", false}}, ""},
      {"ipopt", {{"plugin", "solver/ipopt"}}, ""},
      {"nlopt", {{"plugin", "solver/nlopt"}}, ""},
  };
  // CLOTHMPC_BENCH_SOLVER: one more solver entry (a JSON object, e.g. {"plugin": "solver/sqp",
  // "tol": 1e-6}), the rows "solver:custom/...", to time a solver's options on the same requests.
  if (const char* env = std::getenv("CLOTHMPC_BENCH_SOLVER"); env != nullptr && *env != '\0') {
    const json entry = json::parse(env, nullptr, false);
    if (!entry.is_object() || !entry.contains("plugin")) {
      std::fprintf(stderr, "CLOTHMPC_BENCH_SOLVER=%s: expected a JSON object with \"plugin\"\n", env);
      std::exit(2);
    }
    solvers.push_back({"custom", entry, ""});
  }
  std::vector<Case> cases;
  for (const auto& [label, entry, plugin_file] : solvers) {
    for (const auto& [n, ts_ms] : std::vector<std::pair<int, int>>{{4, 20}, {7, 20}, {10, 20}, {7, 10}, {10, 10}}) {
      for (int hp : {10, 15, 25, 50}) {
        for (bool link : {true, false}) {
          for (bool warm : {true, false}) {
            Case c;
            c.solver = label;
            c.entry = entry;
            c.plugin_file = plugin_file;
            c.n = n;
            c.ts_ms = ts_ms;
            c.hp = hp;
            c.link = link;
            c.warm = warm;
            cases.push_back(c);
          }
        }
      }
    }
  }
  return cases;
}

}  // namespace
}  // namespace clothmpc

int main(int argc, char** argv) {
  double min_time_s = 1.0;
  if (const char* env = std::getenv("CLOTHMPC_BENCH_MIN_TIME_S"); env != nullptr && *env != '\0') {
    min_time_s = std::atof(env);
  }
  for (const clothmpc::Case& c : clothmpc::Cases()) {
    benchmark::RegisterBenchmark(c.Name().c_str(),
                                 [c](benchmark::State& state) { clothmpc::RunCase(state, c); })
        ->Unit(benchmark::kMillisecond)
        ->MinTime(min_time_s);
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
