// The cross-model hidden-effect set of `clothmpc diagnose` (docs/discrepancy.md "Across models"): the truth
// is one SOM at n 10 and Ts 10 ms (configs/diagnose/cross/*_truth.json, the probe at 10 ms), the
// base that diagnoses it is the OTHER SOM at n 5 and Ts 20 ms with the truth's mass
// (*_base.json): Bullet's mass-spring body against the inextensible FEM, with another
// integrator and another constraint scheme. The recordings are camera-like: frame intervals
// jittered in [80, 125] ms, 2 % of the frames lost, 3 mm of white noise per coordinate on top
// of the simulated Kinect, a command track at 100 Hz, two recordings per case. Magnitudes are
// drawn from physical ranges of the 0.08 kg, 0.30 m cloth (each case says which); every seed
// draws another.
//
// Used by the CI subset (diagnose_cross_test.cc) and the full set (bench_diagnose, cross/...).
#ifndef CLOTHMPC_TESTS_INTEGRATION_CROSS_MODEL_CASES_H_
#define CLOTHMPC_TESTS_INTEGRATION_CROSS_MODEL_CASES_H_

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli_runner.h"

namespace clothmpc::testing::cross {

using nlohmann::json;

inline double U(std::mt19937_64& g, double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(g); }
inline double Sign(std::mt19937_64& g) { return std::bernoulli_distribution(0.5)(g) ? 1.0 : -1.0; }

// The truth cloth: 0.08 kg over 0.30 m x 0.30 m.
constexpr double kMass = 0.08, kWidth = 0.30, kG = 9.81;
constexpr double kRho = kMass / (kWidth * kWidth);     // 0.889 kg/m^2
constexpr double kWeightPerWidth = kMass * kG / kWidth;  // 2.62 N/m

/// One hidden effect: how it is drawn and how its fit is judged.
struct Effect {
  std::string plugin;
  std::function<json(std::mt19937_64&)> draw;    ///< the effect entry
  /// The judged quantity of an entry on a mesh of `cells` quads per row (bending is compared as
  /// the rigidity B = k_b h², h = width / cells: the same k_b is another B on another mesh).
  std::function<double(const json&, int cells)> judged;
  double tolerance = 0.3;                        ///< relative, as the same-model suite's
  double abs_tolerance = 0;
};

inline double DragPressure(const json& e, int /*cells*/) {
  const double v = 0.2;  // m/s, the probe's normal speeds
  return e.value("linear_n_s_per_m3", 0.0) * v + e.value("quadratic_n_s2_per_m4", 0.0) * v * v;
}

/// The library's effects at physical magnitudes for the 0.08 kg cloth. Shear is left out: the
/// FEM truth's constraints hold its quads and the Bullet SOM has shear links of its own, so a
/// shear effect is not observable across these two models (docs/discrepancy.md "Across models").
inline const std::vector<Effect>& Effects() {
  static const std::vector<Effect> e = {
      // Drag: c1, c2 in (3..7) rho: decay rates of 3-7 1/s at the probe's speeds.
      {"effect/drag",
       [](std::mt19937_64& g) {
         return json{{"plugin", "effect/drag"}, {"linear_n_s_per_m3", U(g, 3, 7) * kRho}, {"quadratic_n_s2_per_m4", U(g, 3, 7) * kRho}};
       },
       DragPressure, 0.35},
      // Wind across the cloth: 1-2 m/s (a draught; the heavy cloth needs more than the light one).
      {"effect/wind",
       [](std::mt19937_64& g) {
         return json{{"plugin", "effect/wind"}, {"velocity_y_m_per_s", Sign(g) * U(g, 1.0, 2.0)}, {"drag_coefficient", 1.2}};
       },
       [](const json& x, int) { return x.value("velocity_y_m_per_s", 0.0); }, 0.2},
      // A lag is judged as a lag, whichever of the two plug-ins carries it (without tcp.csv
      // the workflow names a command-to-mesh lag and writes the better fit).
      {"effect/actuation_delay",
       [](std::mt19937_64& g) { return json{{"plugin", "effect/actuation_delay"}, {"delay_s", U(g, 0.03, 0.08)}}; },
       [](const json& x, int) { return x.value("delay_s", 0.0) + x.value("latency_s", 0.0); }, 0.15, 0.006},
      {"effect/sensor_latency",
       [](std::mt19937_64& g) { return json{{"plugin", "effect/sensor_latency"}, {"latency_s", U(g, 0.04, 0.12)}}; },
       [](const json& x, int) { return x.value("delay_s", 0.0) + x.value("latency_s", 0.0); }, 0.15, 0.006},
      // A hem of 0.3-0.6 times the cloth's mass.
      {"effect/hem_mass",
       [](std::mt19937_64& g) { return json{{"plugin", "effect/hem_mass"}, {"extra_mass_kg", U(g, 0.3, 0.6) * kMass}}; },
       [](const json& x, int) { return x.value("extra_mass_kg", 0.0); }, 0.25},
      // Bending of 0.35-0.7 times the weight per width.
      {"effect/bending",
       [](std::mt19937_64& g) {
         return json{{"plugin", "effect/bending"}, {"bending_stiffness_n_per_m", U(g, 0.35, 0.7) * kWeightPerWidth}};
       },
       [](const json& x, int cells) { return x.value("bending_stiffness_n_per_m", 0.0) * std::pow(kWidth / cells, 2); }, 0.3},
      {"effect/sag_offset",
       [](std::mt19937_64& g) {
         return json{{"plugin", "effect/sag_offset"}, {"delta_g_m_per_s2", Sign(g) * U(g, 2.5, 4.0)}, {"cloth_mass_kg", kMass}};
       },
       [](const json& x, int) { return x.value("delta_g_m_per_s2", 0.0); }, 0.3},
      // A gripper that sags 6-12 mm under the cloth's weight.
      {"effect/gripper_compliance",
       [](std::mt19937_64& g) {
         return json{{"plugin", "effect/gripper_compliance"}, {"compliance_m_per_n", U(g, 0.006, 0.012) / (kMass * kG)},
                     {"cloth_mass_kg", kMass}};
       },
       [](const json& x, int) { return x.value("compliance_m_per_n", 0.0); }, 0.3},
  };
  return e;
}

inline const Effect& EffectNamed(const std::string& plugin) {
  for (const Effect& e : Effects()) {
    if (e.plugin == plugin) return e;
  }
  throw std::runtime_error("no cross-model effect " + plugin);
}

/// A direction: which cloth makes the data and which diagnoses it.
struct Direction {
  std::string name, truth, base;  ///< configs/diagnose/cross/<base>.json; the truth's config below
  int truth_cells = 9, base_cells = 4;  ///< quads per row: n 10 and n 5
  bool third_cloth = false;  ///< the truth is the test-only XPBD cloth (tests/fixtures/cross/)
  /// The truth's config, relative to the source folder.
  std::string TruthConfig() const {
    return third_cloth ? "tests/fixtures/cross/" + truth + ".json" : "configs/diagnose/cross/" + truth + ".json";
  }
  /// The environment synth needs for the truth: the test plug-in folder for the third cloth.
  std::string TruthEnv() const { return third_cloth ? "CLOTHMPC_PLUGIN_PATH='" CLOTHMPC_TEST_PLUGIN_DIR "'" : ""; }
};
/// Bullet's soft body against the FEM each way, and a third simulator (model/xpbd_cloth, written
/// for these tests only: XPBD in small steps, compliant distance constraints) against both.
inline const std::vector<Direction>& Directions() {
  static const std::vector<Direction> d = {{"bullet10_to_fem5", "bullet10_truth", "fem5_base", 9, 4, false},
                                           {"fem10_to_bullet5", "fem10_truth", "bullet5_base", 9, 4, false},
                                           {"xpbd10_to_fem5", "xpbd10_truth", "fem5_base", 9, 4, true},
                                           {"xpbd10_to_bullet5", "xpbd10_truth", "bullet5_base", 9, 4, true}};
  return d;
}

struct Case {
  Direction direction;
  std::vector<std::string> hidden;  ///< plug-ins (empty: a clean recording)
  uint64_t seed = 1;
  bool with_tcp = false;
};

struct Outcome {
  json hidden = json::array();
  std::vector<std::string> named;  ///< the effects diagnosis.json names
  std::string verdict;
  bool exact = false;       ///< exactly the hidden effects (a lag without tcp.csv: either lag plug-in)
  bool observable = true;   ///< the hidden effect, fitted on the base, passes the rules (round 1)
  double rel_error = std::numeric_limits<double>::quiet_NaN();  ///< of the judged quantity (single effects)
  /// The range of the judged quantity the diagnosis says the data support, as a factor of the
  /// fitted value (diagnosis.json effects[0].magnitude), and whether the truth is inside it.
  double range_low = std::numeric_limits<double>::quiet_NaN(), range_high = std::numeric_limits<double>::quiet_NaN();
  double truth_factor = std::numeric_limits<double>::quiet_NaN();  ///< truth / fitted
  bool truth_in_range = false;
  double before = 0, after = 0, oracle = 0;                      ///< held-out mesh RMSE [m]
  double gap_closed = std::numeric_limits<double>::quiet_NaN();  ///< (before - after) / (before - oracle)
  double seconds = 0;
  std::string error;  ///< a failed command
};

inline std::string Quoted(const json& j) { return "'" + j.dump() + "'"; }

/// A hidden effect's entry with the same physical magnitude on a mesh of `to_cells` quads per
/// row: the bending's k_b is a second-difference stiffness, B / h² for a rigidity B, so it scales
/// with (to_cells / from_cells)²; every other effect's parameters do not depend on the mesh.
inline json OnMesh(json entry, int from_cells, int to_cells) {
  if (entry.value("plugin", "") == "effect/bending" && entry.contains("bending_stiffness_n_per_m")) {
    const double r = static_cast<double>(to_cells) / from_cells;
    entry["bending_stiffness_n_per_m"] = entry["bending_stiffness_n_per_m"].get<double>() * r * r;
  }
  return entry;
}

inline bool IsLag(const std::string& p) { return p == "effect/actuation_delay" || p == "effect/sensor_latency"; }

/// Runs one case: synth on the truth, diagnose with the base (`jobs` candidates at a time: the
/// same diagnosis at any -j), and reads the outcome.
inline Outcome Run(const Case& c, int max_effects = 3, int jobs = 1) {
  Outcome o;
  std::mt19937_64 gen(c.seed * 1000 + 7);
  for (const std::string& p : c.hidden) o.hidden.push_back(EffectNamed(p).draw(gen));
  std::string tag = c.direction.name;
  for (const std::string& p : c.hidden) tag += "_" + p.substr(p.find('/') + 1);
  const std::filesystem::path dir = FreshDir("cross_" + tag + "_" + std::to_string(c.seed));
  const std::string truth = c.direction.TruthConfig();
  const std::string base = "configs/diagnose/cross/" + c.direction.base + ".json";
  // A session of two recordings of the same cloth (another camera clock, another noise): one
  // 6 s probe gives 7 held-out blocks, where one bad block already keeps the one-sided Wilcoxon
  // test above 0.05.
  std::string recordings;
  for (int k = 0; k < 2; ++k) {
    const std::filesystem::path rec = dir / ("rec" + std::to_string(k));
    const CliResult s = RunCli("synth " + truth + " --out '" + rec.string() + "' --seed " + std::to_string(c.seed + 500 * k) +
                               " --frame-interval-s 0.08:0.125 --drop-fraction 0.02 --node-noise-m 0.003" +
                               (c.with_tcp ? " --with-tcp" : "") + " --set /som/effects=" + Quoted(o.hidden),
                               c.direction.TruthEnv());
    if (s.exit_code != 0) {
      o.error = "synth: " + s.err;
      return o;
    }
    recordings += " --recording '" + rec.string() + "'";
  }
  const CliResult d = RunCli("diagnose " + base + recordings + " --out '" + (dir / "diag").string() +
                             "' --max-effects " + std::to_string(max_effects) + " --no-plot --quiet -j " + std::to_string(jobs));
  if (d.exit_code != 0) {
    o.error = "diagnose: " + d.err;
    return o;
  }
  const json r = ReadJson(dir / "diag" / "diagnosis.json");
  o.verdict = r["verdict"].get<std::string>();
  for (const json& e : r["effects"]) o.named.push_back(e["plugin"].get<std::string>());
  o.before = r["heldout_rmse_before_m"]["mesh"].get<double>();
  o.after = r["heldout_rmse_after_m"]["mesh"].get<double>();
  // Exactly the hidden effects. Without tcp.csv a lag is a command-to-mesh lag: either lag
  // plug-in is right, and the verdict must say "command-to-mesh lag".
  std::vector<std::string> want = c.hidden, got = o.named;
  auto lag_of = [&](std::vector<std::string>& v) {
    for (std::string& p : v) {
      if (IsLag(p) && !c.with_tcp) p = "lag";
    }
    std::sort(v.begin(), v.end());
  };
  lag_of(want);
  lag_of(got);
  o.exact = want == got;
  if (o.exact && !c.with_tcp && std::find(want.begin(), want.end(), "lag") != want.end()) {
    o.exact = o.verdict.find("command-to-mesh lag") != std::string::npos;
  }
  // Observability: each hidden effect, fitted as the workflow fits it (the base, or the model
  // of that round, with the effect added), passes the rules in some round. A single effect is
  // judged in round 1, against the re-fitted base.
  if (!c.hidden.empty() && !r["rounds"].empty()) {
    o.observable = true;
    for (const std::string& h : c.hidden) {
      bool seen = false;
      for (const json& round : r["rounds"]) {
        for (const json& f : round["candidates"]) {
          const std::string p = f["plugin"].get<std::string>();
          const bool same = p == h || (!c.with_tcp && IsLag(p) && IsLag(h));
          seen = seen || (same && f["significant"].get<bool>());
        }
        if (c.hidden.size() == 1) break;
      }
      o.observable = o.observable && seen;
    }
  }
  if (c.hidden.size() == 1 && !r["rounds"].empty()) {
    if (!o.named.empty() && o.exact) {
      const Effect& e = EffectNamed(c.hidden[0]);
      const double truth_value = e.judged(o.hidden[0], c.direction.truth_cells);
      const double fitted = e.judged(r["effects"][0]["entry"], c.direction.base_cells);
      o.rel_error = std::abs(fitted - truth_value) / std::abs(truth_value);
      // Every judged quantity is linear in the effect's fitted parameters, so the range's
      // factors apply to it directly.
      const json& m = r["effects"][0]["magnitude"];
      o.range_low = m["factor_low"].get<double>(), o.range_high = m["factor_high"].get<double>();
      o.truth_factor = fitted != 0 ? truth_value / fitted : std::numeric_limits<double>::infinity();
      o.truth_in_range = o.truth_factor >= o.range_low && o.truth_factor <= o.range_high;
    }
  }
  // The oracle: the base with the hidden effects inserted at their true values, on its own mesh
  // (OnMesh: the same rigidity, not the same k_b), its own parameters re-fitted as the workflow
  // does, as in the same-model suite. Across models the true magnitude need not be the base's
  // best, so a fit can end below it (gap closed > 1).
  o.oracle = o.before;
  if (!c.hidden.empty()) {
    json on_base = json::array();
    for (const json& e : o.hidden) on_base.push_back(OnMesh(e, c.direction.truth_cells, c.direction.base_cells));
    const CliResult orc = RunCli("diagnose " + base + " --set /som/effects=" + Quoted(on_base) + recordings + " --out '" +
                                 (dir / "oracle").string() + "' --max-effects 0 --no-plot --quiet -j " + std::to_string(jobs));
    if (orc.exit_code == 0) o.oracle = ReadJson(dir / "oracle" / "diagnosis.json")["heldout_rmse_before_m"]["mesh"].get<double>();
  }
  if (!c.hidden.empty() && o.before > o.oracle) o.gap_closed = (o.before - o.after) / (o.before - o.oracle);
  std::filesystem::remove_all(dir);
  return o;
}

/// The tolerance check of a single effect's fit (the same-model suite's tolerances).
inline bool WithinTolerance(const Case& c, const Outcome& o) {
  if (c.hidden.size() != 1 || std::isnan(o.rel_error)) return false;
  const Effect& e = EffectNamed(c.hidden[0]);
  const double truth_value = std::abs(e.judged(o.hidden[0], c.direction.truth_cells));
  return o.rel_error * truth_value <= std::max(e.tolerance * truth_value, e.abs_tolerance);
}

}  // namespace clothmpc::testing::cross

#endif  // CLOTHMPC_TESTS_INTEGRATION_CROSS_MODEL_CASES_H_
