// bench_diagnose: `clothmpc diagnose` on what the CI suite cannot afford (docs/discrepancy.md, "Benchmark"): longer recordings (the paper's traj 10, 25 s, beside the 6 s probe),
// the FEM SOM at the paper's n 10 beside the suite's n 5, and more seeds (each seed draws another
// magnitude in the suite's ranges). One iteration = `clothmpc synth` with the hidden effect,
// `clothmpc diagnose` against the model without it (the full candidate library, one round), and
// the oracle replay (the model with the true effect). Besides the wall time it reports, as
// counters: named (1 when exactly the hidden effect is named), rel_error (|fitted − hidden| /
// hidden of the judged quantity), gap_closed (1 − (after − oracle) / (before − oracle)), the
// held-out mesh RMSE before / after / oracle in mm, and frames.
//
//   build/bin/bench_diagnose --benchmark_filter='drag/probe' --benchmark_out=diag.json
//
// Cases: drag (judged by the drag pressure at 0.2 m/s, as the suite), actuation delay with the
// measured arm (tcp.csv), hem mass. Seeds 1..3 (CLOTHMPC_BENCH_SEEDS=N for more).
#include <benchmark/benchmark.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "cli_runner.h"
#include "cross_model_cases.h"

namespace {

namespace fs = std::filesystem;
using clothmpc::testing::CliResult;
using clothmpc::testing::FreshDir;
using clothmpc::testing::ReadJson;
using clothmpc::testing::RunCli;
using nlohmann::json;

double U(std::mt19937_64& g, double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(g); }

struct EffectCase {
  std::string name;
  bool with_tcp = false;
  std::function<json(std::mt19937_64&)> draw;
  /// The judged quantity of an effect entry (hidden or fitted).
  std::function<double(const json& entry)> judged;
  std::string plugin;
};

double DragPressure(const json& e) {
  const double v = 0.2;  // m/s, the probe's normal speeds
  return e.value("linear_n_s_per_m3", 0.0) * v + e.value("quadratic_n_s2_per_m4", 0.0) * v * v;
}

const std::vector<EffectCase>& Cases() {
  static const std::vector<EffectCase> cases = {
      {"drag", false,
       [](std::mt19937_64& g) {
         return json::array({{{"plugin", "effect/drag"}, {"linear_n_s_per_m3", U(g, 0.6, 1.4)}, {"quadratic_n_s2_per_m4", U(g, 0.6, 1.4)}}});
       },
       DragPressure, "effect/drag"},
      {"delay", true,
       [](std::mt19937_64& g) { return json::array({{{"plugin", "effect/actuation_delay"}, {"delay_s", U(g, 0.03, 0.08)}}}); },
       [](const json& e) { return e.value("delay_s", 0.0); }, "effect/actuation_delay"},
      {"hem", false,
       [](std::mt19937_64& g) { return json::array({{{"plugin", "effect/hem_mass"}, {"extra_mass_kg", U(g, 0.006, 0.012)}}}); },
       [](const json& e) { return e.value("extra_mass_kg", 0.0); }, "effect/hem_mass"},
  };
  return cases;
}

struct Bench {
  std::string trajectory;  ///< relative to the source folder (a --set path is the CLI's cwd's)
  int n_rows = 5;
  /// The FEM's projection tolerance [%]; 0 = fem5.json's (0.01, the suite's: docs/discrepancy.md).
  double tolerance_percent = 0;
};

std::string Quoted(const json& j) { return "'" + j.dump() + "'"; }

struct Speed {
  int threads = 1;   ///< diagnose -j
  bool refit = false;  ///< the base's own parameters fitted first (the CLI's default)
};

void Diagnose(benchmark::State& state, const EffectCase& c, const Bench& b, uint64_t seed, const Speed& speed = {}) {
  std::mt19937_64 gen(seed);
  const json hidden = c.draw(gen);
  const std::string cfg = "configs/diagnose/fem5.json";
  std::string sets = " --set /reference/trajectory=" + Quoted(json(b.trajectory)) + " --set /som/n_rows=" +
                     std::to_string(b.n_rows) + " --set /sensor/n_rows=" + std::to_string(b.n_rows) +
                     (b.tolerance_percent > 0 ? " --set /som/tolerance_percent=" + json(b.tolerance_percent).dump() : "");
  double named = 0, rel = 0, closed = 0, before = 0, after = 0, oracle = 0, frames = 0, diagnose_s = 0;
  for (auto _ : state) {
    const fs::path dir = FreshDir("bench_diagnose");
    const CliResult s = RunCli("synth " + cfg + sets + " --set /som/effects=" + Quoted(hidden) + " --seed " +
                               std::to_string(seed) + (c.with_tcp ? " --with-tcp" : "") + " --out '" +
                               (dir / "rec").string() + "'");
    if (s.exit_code != 0) {
      state.SkipWithError(("synth failed: " + s.err).c_str());
      break;
    }
    const auto d0 = std::chrono::steady_clock::now();
    const CliResult d = RunCli("diagnose " + cfg + sets + " --recording '" + (dir / "rec").string() + "' --out '" +
                               (dir / "diag").string() + "' --max-effects 1 --no-plot --quiet -j " +
                               std::to_string(speed.threads) + (speed.refit ? "" : " --no-refit"));
    diagnose_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - d0).count();
    const CliResult o = RunCli("diagnose " + cfg + sets + " --set /som/effects=" + Quoted(hidden) + " --recording '" +
                               (dir / "rec").string() + "' --out '" + (dir / "oracle").string() +
                               "' --max-effects 0 --no-plot --quiet --no-refit");
    if (d.exit_code != 0 || o.exit_code != 0) {
      state.SkipWithError(("diagnose failed: " + d.err + o.err).c_str());
      break;
    }
    const json r = ReadJson(dir / "diag" / "diagnosis.json");
    before = r["heldout_rmse_before_m"]["mesh"].get<double>();
    after = r["heldout_rmse_after_m"]["mesh"].get<double>();
    oracle = ReadJson(dir / "oracle" / "diagnosis.json")["heldout_rmse_before_m"]["mesh"].get<double>();
    named = r["effects"].size() == 1 && r["effects"][0]["plugin"] == c.plugin ? 1 : 0;
    const double truth = c.judged(hidden[0]);
    rel = named ? std::abs(c.judged(r["effects"][0]["entry"]) - truth) / truth : NAN;
    closed = before > oracle ? 1.0 - (after - oracle) / (before - oracle) : NAN;
    int rows = -1;
    {
      std::ifstream mesh(dir / "rec" / "mesh.csv");
      for (std::string line; std::getline(mesh, line);) ++rows;
    }
    frames = rows;
    fs::remove_all(dir);
  }
  state.counters["named"] = named;
  state.counters["rel_error"] = rel;
  state.counters["gap_closed"] = closed;
  state.counters["before_mm"] = before * 1e3;
  state.counters["after_mm"] = after * 1e3;
  state.counters["oracle_mm"] = oracle * 1e3;
  state.counters["frames"] = frames;
  state.counters["hidden"] = c.judged(hidden[0]);
  state.counters["diagnose_s"] = diagnose_s;  // the diagnose command alone (wall), without synth and the oracle
}

// Each cross case's diagnoses at -j N (CLOTHMPC_BENCH_JOBS, default 2: the benchmark runs alone;
// the diagnosis is the same at any -j, measured on a case: 26 s at -j 2, 47 s at -j 1).
int BenchJobs() {
  const char* s = std::getenv("CLOTHMPC_BENCH_JOBS");
  return s != nullptr && std::atoi(s) > 0 ? std::atoi(s) : 2;
}

// The cross-model set (cross_model_cases.h): one iteration = synth on the truth SOM, diagnose
// with the other SOM. Counters: exact (1 when exactly the hidden effects are named, none on a
// clean case), observable (the hidden effect fitted on the base passes the rules), within_tol
// (the fitted magnitude within the same-model tolerance), rel_error, in_range (the truth inside
// the magnitude range the diagnosis states; range_low / range_high / truth_factor as factors of
// the fitted value), gap_closed, the held-out
// mesh RMSE before / after / oracle in mm, named (the count of named effects).
void Cross(benchmark::State& state, const clothmpc::testing::cross::Case& c) {
  namespace cross = clothmpc::testing::cross;
  cross::Outcome o;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    o = cross::Run(c, 3, BenchJobs());
    o.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!o.error.empty()) {
      state.SkipWithError(o.error.c_str());
      return;
    }
  }
  state.counters["exact"] = o.exact ? 1 : 0;
  state.counters["observable"] = o.observable ? 1 : 0;
  state.counters["within_tol"] = cross::WithinTolerance(c, o) ? 1 : 0;
  state.counters["rel_error"] = o.rel_error;
  state.counters["in_range"] = o.truth_in_range ? 1 : 0;
  state.counters["range_low"] = o.range_low;
  state.counters["range_high"] = o.range_high;
  state.counters["truth_factor"] = o.truth_factor;
  state.counters["gap_closed"] = o.gap_closed;
  state.counters["before_mm"] = o.before * 1e3;
  state.counters["after_mm"] = o.after * 1e3;
  state.counters["oracle_mm"] = o.oracle * 1e3;
  state.counters["named"] = static_cast<double>(o.named.size());
  std::string named;
  for (const std::string& p : o.named) named += (named.empty() ? "" : "+") + p;
  state.SetLabel((named.empty() ? std::string("none") : named) + " | hidden " + o.hidden.dump());
}

int Seeds() {
  const char* s = std::getenv("CLOTHMPC_BENCH_SEEDS");
  return s != nullptr && std::atoi(s) > 0 ? std::atoi(s) : 3;
}

const int kRegistered = [] {
  const std::vector<std::pair<std::string, Bench>> benches = {
      {"probe_n5", {"configs/diagnose/probe_traj.json", 5}},     // the suite's bench (6 s)
      {"probe_n10", {"configs/diagnose/probe_traj.json", 10}},   // the paper's mesh size
      {"traj10_n5", {"configs/trajectories/traj10.json", 5}},    // the paper's 25 s 3D trajectory
  };
  namespace cross = clothmpc::testing::cross;
  std::vector<std::pair<std::string, cross::Case>> cross_cases;
  for (const cross::Direction& d : cross::Directions()) {
    for (int seed = 1; seed <= Seeds(); ++seed) {
      const uint64_t sd = static_cast<uint64_t>(seed);
      cross_cases.push_back({"cross/" + d.name + "/clean/seed:" + std::to_string(seed), {d, {}, sd, false}});
      for (const cross::Effect& e : cross::Effects()) {
        const std::string short_name = e.plugin.substr(e.plugin.find('/') + 1);
        cross_cases.push_back({"cross/" + d.name + "/" + short_name + "/seed:" + std::to_string(seed), {d, {e.plugin}, sd, false}});
      }
      cross_cases.push_back({"cross/" + d.name + "/actuation_delay_tcp/seed:" + std::to_string(seed),
                             {d, {"effect/actuation_delay"}, sd, true}});
      cross_cases.push_back({"cross/" + d.name + "/hem_mass+sensor_latency/seed:" + std::to_string(seed),
                             {d, {"effect/hem_mass", "effect/sensor_latency"}, sd, false}});
      cross_cases.push_back({"cross/" + d.name + "/sag_offset+drag/seed:" + std::to_string(seed),
                             {d, {"effect/sag_offset", "effect/drag"}, sd, false}});
    }
  }
  for (const auto& [name, c] : cross_cases) {
    benchmark::RegisterBenchmark(name.c_str(), [c = c](benchmark::State& st) { Cross(st, c); })
        ->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();
  }
  for (const EffectCase& c : Cases()) {
    for (const auto& [bench_name, bench] : benches) {
      for (int seed = 1; seed <= Seeds(); ++seed) {
        const std::string name = c.name + "/" + bench_name + "/seed:" + std::to_string(seed);
        benchmark::RegisterBenchmark(name.c_str(), [c, bench, seed](benchmark::State& st) {
          Diagnose(st, c, bench, static_cast<uint64_t>(seed));
        })->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();
      }
    }
  }
  // The user's wait (docs/discrepancy.md, "Speed"): one round of the full library with the
  // CLI's defaults (the base re-fitted first) at -j 2, on the probe and on the paper's 25 s
  // trajectory, at the paper's n 10; the counter diagnose_s is the figure. With the suite's
  // FEM (tolerance 0.01 %) and with the paper's SOM as it ships (the FEM's default, 0.1 %).
  for (const auto& [bench_name, bench] : std::vector<std::pair<std::string, Bench>>{
           {"probe_n10", {"configs/diagnose/probe_traj.json", 10}},
           {"traj10_n10", {"configs/trajectories/traj10.json", 10}},
           {"probe_n10_tol0.1", {"configs/diagnose/probe_traj.json", 10, 0.1}},
           {"traj10_n10_tol0.1", {"configs/trajectories/traj10.json", 10, 0.1}}}) {
    const EffectCase c = Cases()[0];
    const std::string name = "speed/" + c.name + "/" + bench_name + "/j:2";
    benchmark::RegisterBenchmark(name.c_str(), [c, bench = bench](benchmark::State& st) {
      Diagnose(st, c, bench, 1, {2, true});
    })->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();
  }
  return 0;
}();

}  // namespace

BENCHMARK_MAIN();
