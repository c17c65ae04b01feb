// The hidden-effect suite of `clothmpc diagnose` (docs/discrepancy.md): for each candidate effect,
// `clothmpc synth` makes a recording of the FEM SOM n 5 (some of the Bullet SOM n 5) on the probe
// trajectory (configs/diagnose/probe_traj.json, 6 s at 20 ms; shear: the Bullet SOM without its
// shear links on shear_probe_traj.json, 5 s at 10 ms) with that effect switched on at a
// magnitude drawn from the case's seed, seen by the simulated Kinect and the vision chain; then
// `clothmpc diagnose` runs against the same config WITHOUT the effect. Each case asserts that
// the right effect is named, that its fitted magnitude is within the stated tolerance of the
// hidden one, and that the held-out gap shrinks by at least half. The gap is the held-out mesh
// RMSE above the "oracle" floor: the RMSE of the config WITH the true effect (the same replay of
// the same recording), which holds the vision's systematic error and the FEM's sensitivity to
// its start (docs/discrepancy.md); the raw before/after RMSE is asserted to fall too.
// The seeds are fixed here; a different seed draws a different magnitude. The base here is the
// truth without the effect, tuned exactly, so it is diagnosed with --no-refit: the base's own
// damping would take up a drag (the two are the same physics on the probe), which
// BaseDampingTakesUpAHiddenDrag below shows with the default re-fit.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <random>
#include <string>

#include "cli_runner.h"

namespace clothmpc::testing {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;
using nlohmann::json;

// What a case hides and how the fit is judged.
struct Case {
  std::string name;
  std::string config;  ///< configs/diagnose/<config>.json
  uint64_t seed = 1;
  bool with_tcp = false;
  double node_noise_m = 0;
  int max_effects = 2;  ///< 1 for most single effects (CI time); drag, clean and the pair iterate
  /// The hidden effects (drawn from the seed's generator).
  std::function<json(std::mt19937_64&)> draw;
  /// Checks diagnosis.json against the hidden effects.
  std::function<void(const json& diagnosis, const json& hidden)> check;
  /// Whether the held-out gap above the oracle must halve: false where the hidden effect is not
  /// visible on the bench (shear_fem), so there is no gap to close.
  bool judge_gap = true;
};

// gtest prints the case by its name, not its bytes.
void PrintTo(const Case& c, std::ostream* os) { *os << c.name << " (seed " << c.seed << ")"; }

double U(std::mt19937_64& g, double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(g); }
double Sign(std::mt19937_64& g) { return std::bernoulli_distribution(0.5)(g) ? 1.0 : -1.0; }

// The fitted value of `key` of the named effect `plugin` (its entry in the augmented model).
double Fitted(const json& d, const std::string& plugin, const std::string& key) {
  for (const json& e : d["effects"]) {
    if (e["plugin"] == plugin) return e["entry"][key].get<double>();
  }
  ADD_FAILURE() << plugin << " was not named; verdict: " << d["verdict"];
  return std::nan("");
}

std::vector<std::string> Named(const json& d) {
  std::vector<std::string> out;
  for (const json& e : d["effects"]) out.push_back(e["plugin"].get<std::string>());
  return out;
}

// One named effect, the right one.
void ExpectOnly(const json& d, const std::string& plugin) {
  EXPECT_EQ(Named(d), std::vector<std::string>{plugin}) << d["verdict"] << "\n" << d["rounds"][0]["evidence"];
}

void ExpectNear(double fitted, double truth, double rel, double abs, const std::string& what) {
  EXPECT_NEAR(fitted, truth, std::max(abs, rel * std::abs(truth))) << what << ": fitted " << fitted << ", hidden " << truth;
}

std::string Quoted(const json& j) { return "'" + j.dump() + "'"; }

class Hidden : public ::testing::TestWithParam<Case> {};

TEST_P(Hidden, NamedFittedAndTheGapShrinks) {
  const Case& c = GetParam();
  std::mt19937_64 gen(c.seed);
  const json hidden = c.draw(gen);
  const fs::path dir = FreshDir("diagnose_" + c.name);
  const std::string cfg = "configs/diagnose/" + c.config + ".json";
  std::string synth = "synth " + cfg + " --out '" + (dir / "rec").string() + "' --seed " + std::to_string(c.seed) +
                      " --set /som/effects=" + Quoted(hidden);
  if (c.with_tcp) synth += " --with-tcp";
  if (c.node_noise_m > 0) synth += " --node-noise-m " + std::to_string(c.node_noise_m);
  const CliResult s = RunCli(synth);
  ASSERT_EQ(s.exit_code, 0) << s.err;
  // Nothing in the recording names the effect.
  const std::string meta = ReadFile(dir / "rec" / "meta.json");
  EXPECT_THAT(meta, Not(HasSubstr("effect")));
  EXPECT_FALSE(fs::exists(dir / "rec" / "config.resolved.json"));
  EXPECT_EQ(fs::exists(dir / "rec" / "tcp.csv"), c.with_tcp);

  const CliResult r = RunCli("diagnose " + cfg + " --recording '" + (dir / "rec").string() + "' --out '" + (dir / "diag").string() +
                             "' --max-effects " + std::to_string(c.max_effects) + " --no-plot --quiet --no-refit");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json d = ReadJson(dir / "diag" / "diagnosis.json");
  c.check(d, hidden);
  const double before = d["heldout_rmse_before_m"]["mesh"], after = d["heldout_rmse_after_m"]["mesh"];
  // The no-model baseline beside the lower corners, on the same held-out frames: the same
  // recording before and after, and a model of the cloth that made it beats it once fitted.
  const json& hb = d["heldout_rmse_before_m"];
  const json& ha = d["heldout_rmse_after_m"];
  EXPECT_EQ(hb["rigid_lower_corners"], ha["rigid_lower_corners"]);
  EXPECT_NEAR(ha["skill_vs_rigid"].get<double>(),
              1 - ha["lower_corners"].get<double>() / ha["rigid_lower_corners"].get<double>(), 1e-12);
  if (c.judge_gap) {
    EXPECT_GT(ha["skill_vs_rigid"].get<double>(), 0) << c.name;
  }
  // How sure each magnitude is: a range around the fit, and on data of the base model itself
  // (one effect hidden, one named, one fitted key) the hidden value inside it.
  std::string ranges;
  for (const json& e : d["effects"]) {
    ASSERT_TRUE(e.contains("magnitude")) << e.dump();
    const json& m = e["magnitude"];
    EXPECT_LE(m["factor_low"].get<double>(), 1.0);
    EXPECT_GE(m["factor_high"].get<double>(), 1.0);
    for (auto it = m["parameters"].begin(); it != m["parameters"].end(); ++it) {
      const double lo = it.value()["low"], hi = it.value()["high"];
      char buf[160];
      std::snprintf(buf, sizeof(buf), "%s%s in [%.4g, %.4g]", ranges.empty() ? "" : ", ", it.key().c_str(), lo, hi);
      ranges += buf;
      if (hidden.size() == 1 && d["effects"].size() == 1 && hidden[0]["plugin"] == e["plugin"] && m["parameters"].size() == 1) {
        const double truth = hidden[0][it.key()];
        EXPECT_TRUE(truth >= lo && truth <= hi) << c.name << ": hidden " << it.key() << " = " << truth << " outside the stated range ["
                                                << lo << ", " << hi << "]";
      }
    }
  }
  json fitted = json::array();
  for (const json& e : d["effects"]) fitted.push_back(e["entry"]);
  // One line per case for the table of docs/discrepancy.md (ctest -V).
  std::printf("[diagnose] %s: hidden %s; named %s; fitted %s (the data support %s); held-out mesh RMSE %.2f -> %.2f mm\n",
              c.name.c_str(), hidden.dump().c_str(), d["verdict"].dump().c_str(), fitted.dump().c_str(), ranges.c_str(), before * 1e3,
              after * 1e3);
  if (hidden.empty() || !c.judge_gap) return;  // nothing to shrink (see those cases)
  // The oracle: the same replay with the true effects on the model.
  const CliResult o = RunCli("diagnose " + cfg + " --set /som/effects=" + Quoted(hidden) + " --recording '" + (dir / "rec").string() +
                             "' --out '" + (dir / "oracle").string() + "' --max-effects 0 --no-plot --quiet --no-refit");
  ASSERT_EQ(o.exit_code, 0) << o.err;
  const double floor = ReadJson(dir / "oracle" / "diagnosis.json")["heldout_rmse_before_m"]["mesh"];
  std::printf("[diagnose] %s: oracle %.2f mm\n", c.name.c_str(), floor * 1e3);
  EXPECT_LT(after, before);
  EXPECT_LE(after - floor, 0.5 * (before - floor))
      << "held-out mesh RMSE " << before * 1e3 << " -> " << after * 1e3 << " mm, oracle " << floor * 1e3 << " mm";
  // The augmented config is a config that clothmpc loads as a complete experiment.
  const CliResult v = RunCli("validate '" + (dir / "diag" / "augmented_config.json").string() + "'");
  EXPECT_EQ(v.exit_code, 0) << v.err;
  EXPECT_THAT(v.out, HasSubstr(Named(d).empty() ? "model/fem_som" : Named(d)[0]));
  fs::remove_all(dir);
}

std::vector<Case> Cases() {
  std::vector<Case> cs;
  // Air drag on a 0.3 m cloth: ½ρC_d = 0.5-1 N s²/m⁴ for C_d 0.8-1.7 (a flat plate ~1.2), and a
  // viscous part of the same order at the probe's 0.1-0.3 m/s normal speeds. Judged by the drag
  // pressure at 0.2 m/s (c1 and c2 trade off within one probe): 35 %.
  auto drag = [](std::mt19937_64& g) {
    return json::array({{{"plugin", "effect/drag"}, {"linear_n_s_per_m3", U(g, 0.6, 1.4)}, {"quadratic_n_s2_per_m4", U(g, 0.6, 1.4)}}});
  };
  auto drag_check = [](const json& d, const json& h) {
    ExpectOnly(d, "effect/drag");
    auto p = [](double c1, double c2) { return 0.2 * c1 + 0.04 * c2; };
    ExpectNear(p(Fitted(d, "effect/drag", "linear_n_s_per_m3"), Fitted(d, "effect/drag", "quadratic_n_s2_per_m4")),
               p(h[0]["linear_n_s_per_m3"], h[0]["quadratic_n_s2_per_m4"]), 0.35, 0, "drag pressure at 0.2 m/s");
  };
  cs.push_back({"drag_fem", "fem5", 101, false, 0, 2, drag, drag_check});
  cs.push_back({"drag_bullet", "bullet5", 102, false, 0, 1, drag, drag_check});
  cs.push_back({"drag_fem_noisy", "fem5", 103, false, 0.002, 1, drag, drag_check});  // + 2 mm segmentation noise
  // A draught of 0.6-1.2 m/s (a room's air conditioning, a person walking by) mostly along the
  // cloth's normal (y), some along x: the normal component within 20 %.
  cs.push_back({"wind_fem", "fem5", 104, false, 0, 1,
                [](std::mt19937_64& g) {
                  const double s = Sign(g);
                  return json::array({{{"plugin", "effect/wind"}, {"velocity_y_m_per_s", s * U(g, 0.6, 1.2)},
                                       {"velocity_x_m_per_s", U(g, -0.2, 0.2)}}});
                },
                [](const json& d, const json& h) {
                  ExpectOnly(d, "effect/wind");
                  ExpectNear(Fitted(d, "effect/wind", "velocity_y_m_per_s"), h[0]["velocity_y_m_per_s"], 0.2, 0, "wind normal speed");
                }});
  // The WAM's Cartesian controller and the servo loop: 30-80 ms. With tcp.csv it is told apart
  // from a sensor latency; without, it is a command-to-mesh lag. 15 % or 6 ms.
  auto delay = [](std::mt19937_64& g) { return json::array({{{"plugin", "effect/actuation_delay"}, {"delay_s", U(g, 0.03, 0.08)}}}); };
  cs.push_back({"delay_fem_tcp", "fem5", 105, true, 0, 1, delay, [](const json& d, const json& h) {
                  ExpectOnly(d, "effect/actuation_delay");
                  ExpectNear(Fitted(d, "effect/actuation_delay", "delay_s"), h[0]["delay_s"], 0.15, 0.006, "delay");
                  EXPECT_THAT(d["effects"][0]["evidence"]["text"].get<std::string>(), HasSubstr("the robot's (actuation delay)"));
                }});
  cs.push_back({"delay_fem_no_tcp", "fem5", 106, false, 0, 1, delay, [](const json& d, const json& h) {
                  ASSERT_EQ(d["effects"].size(), 1u) << d["verdict"];
                  EXPECT_EQ(d["effects"][0]["name"], "command-to-mesh lag");
                  EXPECT_THAT(d["effects"][0]["evidence"]["text"].get<std::string>(), HasSubstr("cannot be split into the two without a measured robot path"));
                  const std::string p = d["effects"][0]["plugin"];
                  ExpectNear(Fitted(d, p, p == "effect/actuation_delay" ? "delay_s" : "latency_s"), h[0]["delay_s"], 0.15, 0.006, "lag");
                }});
  // The Kinect frame, the segmentation node and the transport: 40-120 ms (the simulated camera
  // delivers 100 ms after capture).
  cs.push_back({"latency_fem_tcp", "fem5", 107, true, 0, 1,
                [](std::mt19937_64& g) { return json::array({{{"plugin", "effect/sensor_latency"}, {"latency_s", U(g, 0.04, 0.12)}}}); },
                [](const json& d, const json& h) {
                  ExpectOnly(d, "effect/sensor_latency");
                  ExpectNear(Fitted(d, "effect/sensor_latency", "latency_s"), h[0]["latency_s"], 0.15, 0.006, "latency");
                  EXPECT_THAT(d["effects"][0]["evidence"]["text"].get<std::string>(), HasSubstr("the sensing's (sensor latency)"));
                }});
  // A stitched hem: 6-12 g on the 18 g cloth (a third to two thirds of its mass). 25 %.
  auto hem = [](std::mt19937_64& g) { return json::array({{{"plugin", "effect/hem_mass"}, {"extra_mass_kg", U(g, 0.006, 0.012)}}}); };
  auto hem_check = [](const json& d, const json& h) {
    ExpectOnly(d, "effect/hem_mass");
    ExpectNear(Fitted(d, "effect/hem_mass", "extra_mass_kg"), h[0]["extra_mass_kg"], 0.25, 0, "hem mass");
  };
  cs.push_back({"hem_fem", "fem5", 108, false, 0, 1, hem, hem_check});
  cs.push_back({"hem_bullet", "bullet5", 109, false, 0, 1, hem, hem_check});
  // Bending: 0.2-0.4 N/m on the n 5 mesh, a cloth that visibly resists folding yet stays below
  // the explicit force's stability limit at Ts 20 ms (docs/models.md "Effects"). 30 %.
  cs.push_back({"bending_fem", "fem5", 110, false, 0, 1,
                [](std::mt19937_64& g) { return json::array({{{"plugin", "effect/bending"}, {"bending_stiffness_n_per_m", U(g, 0.2, 0.4)}}}); },
                [](const json& d, const json& h) {
                  ExpectOnly(d, "effect/bending");
                  ExpectNear(Fitted(d, "effect/bending", "bending_stiffness_n_per_m"), h[0]["bending_stiffness_n_per_m"], 0.3, 0, "bending");
                }});
  // A wrong gravity / sag: |Δg| 2.5-4 m/s² (the FEM's δ/ρ off by 25-40 %), either sign. 30 %.
  cs.push_back({"sag_fem", "fem5", 111, false, 0, 1,
                [](std::mt19937_64& g) {
                  const double s = Sign(g);
                  return json::array({{{"plugin", "effect/sag_offset"}, {"delta_g_m_per_s2", s * U(g, 2.5, 4.0)}, {"cloth_mass_kg", 0.018}}});
                },
                [](const json& d, const json& h) {
                  ExpectOnly(d, "effect/sag_offset");
                  ExpectNear(Fitted(d, "effect/sag_offset", "delta_g_m_per_s2"), h[0]["delta_g_m_per_s2"], 0.3, 0, "sag offset");
                }});
  // A compliant gripper: 0.07-0.14 m/N, i.e. the corners sag 6-12 mm under half the cloth's
  // weight (a foam-padded or a spring-loaded clamp). 30 %.
  cs.push_back({"compliance_fem", "fem5", 112, false, 0, 1,
                [](std::mt19937_64& g) {
                  return json::array({{{"plugin", "effect/gripper_compliance"}, {"compliance_m_per_n", U(g, 0.07, 0.14)}, {"cloth_mass_kg", 0.018}}});
                },
                [](const json& d, const json& h) {
                  ExpectOnly(d, "effect/gripper_compliance");
                  ExpectNear(Fitted(d, "effect/gripper_compliance", "compliance_m_per_n"), h[0]["compliance_m_per_n"], 0.3, 0, "compliance");
                }});
  // Shear on a cloth that can shear: the Bullet SOM without its own shear links, whose quads only
  // gravity straightens, so effect/shear is its only shear resistance (bullet5_noshear.json,
  // Ts 10 ms). 1-3 N/m: the soft, low-tension end (docs/discrepancy.md "Hidden effects": a rough estimate for
  // a light fabric hanging under its own weight, not a measurement); the springs' fastest mode, ω = 2 sqrt(k/m) for a 0.72 g
  // node, stays at ω Ts = 0.75-1.29 (the held force is stable to ω Ts = 1.95: 6.8 N/m). A 10 %
  // error in k doubles the held-out RMSE on this bench (1.1 -> 2.5 mm at 1 N/m), so 10 %. Named
  // for the right reason: the residual runs along the cloth's rows (sideways in its plane).
  cs.push_back({"shear_bullet", "bullet5_noshear", 118, false, 0, 2,
                [](std::mt19937_64& g) { return json::array({{{"plugin", "effect/shear"}, {"shear_stiffness_n_per_m", U(g, 1.0, 3.0)}}}); },
                [](const json& d, const json& h) {
                  ExpectOnly(d, "effect/shear");
                  ExpectNear(Fitted(d, "effect/shear", "shear_stiffness_n_per_m"), h[0]["shear_stiffness_n_per_m"], 0.1, 0, "shear stiffness");
                  ASSERT_FALSE(d["effects"].empty());
                  const std::vector<std::string> agrees = d["effects"][0]["evidence"]["agrees"];
                  EXPECT_THAT(agrees, ::testing::Contains("along_rows")) << d["effects"][0]["evidence"]["text"];
                }});
  // Shear springs on the inextensible FEM cloth are not a missing effect: its constraints hold
  // the quads, and 1-2.5 N/m (below the held force's limit there, 3 N/m at Ts 20 ms) change
  // the held-out RMSE by less than the FEM's own spread. What must hold: nothing else is named.
  cs.push_back({"shear_fem", "fem5", 113, false, 0, 1,
                [](std::mt19937_64& g) { return json::array({{{"plugin", "effect/shear"}, {"shear_stiffness_n_per_m", U(g, 1.0, 2.5)}}}); },
                [](const json& d, const json&) {
                  const std::vector<std::string> named = Named(d);
                  EXPECT_TRUE(named.empty() || named == std::vector<std::string>{"effect/shear"}) << d["verdict"];
                },
                false});
  // No effect: the base model explains the data to within the noise.
  auto clean_check = [](const json& d, const json&) {
    EXPECT_TRUE(d["effects"].empty()) << d["verdict"] << "\n" << d["rounds"][0]["evidence"];
    EXPECT_EQ(d["verdict"], "no significant missing effect");
    EXPECT_NEAR(d["heldout_rmse_after_m"]["mesh"].get<double>(), d["heldout_rmse_before_m"]["mesh"].get<double>(), 1e-12);
  };
  auto none = [](std::mt19937_64&) { return json::array(); };
  cs.push_back({"clean_fem", "fem5", 114, false, 0, 2, none, clean_check});
  cs.push_back({"clean_bullet", "bullet5", 115, false, 0, 2, none, clean_check});
  // The shear bench's control: its free-shearing base is not "fixed" by shear on clean data.
  cs.push_back({"clean_bullet_noshear", "bullet5_noshear", 119, false, 0, 1, none, clean_check});
  cs.push_back({"clean_fem_noisy", "fem5", 116, false, 0.002, 2, none, clean_check});
  // Two effects together: a delay (with tcp.csv) and drag; both named, in either order.
  cs.push_back({"delay_and_drag_fem", "fem5", 117, true, 0, 3,
                [](std::mt19937_64& g) {
                  return json::array({{{"plugin", "effect/actuation_delay"}, {"delay_s", U(g, 0.03, 0.06)}},
                                      {{"plugin", "effect/drag"}, {"linear_n_s_per_m3", U(g, 0.6, 1.4)}, {"quadratic_n_s2_per_m4", U(g, 0.6, 1.4)}}});
                },
                [](const json& d, const json& h) {
                  EXPECT_THAT(Named(d), ::testing::UnorderedElementsAre("effect/actuation_delay", "effect/drag")) << d["verdict"];
                  ExpectNear(Fitted(d, "effect/actuation_delay", "delay_s"), h[0]["delay_s"], 0.15, 0.006, "delay");
                  auto p = [](double c1, double c2) { return 0.2 * c1 + 0.04 * c2; };
                  ExpectNear(p(Fitted(d, "effect/drag", "linear_n_s_per_m3"), Fitted(d, "effect/drag", "quadratic_n_s2_per_m4")),
                             p(h[1]["linear_n_s_per_m3"], h[1]["quadratic_n_s2_per_m4"]), 0.35, 0, "drag pressure at 0.2 m/s");
                }});
  return cs;
}

INSTANTIATE_TEST_SUITE_P(Effects, Hidden, ::testing::ValuesIn(Cases()),
                         [](const ::testing::TestParamInfo<Case>& i) { return i.param.name; });

// Bad input: one line, exit 2, nothing written.
TEST(DiagnoseInput, BadInputIsOneLineAndWritesNothing) {
  const fs::path dir = FreshDir("diagnose_bad");
  const CliResult missing = RunCli("diagnose configs/diagnose/fem5.json --recording '" + (dir / "none").string() + "' --out '" +
                                   (dir / "out").string() + "'");
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_EQ(std::count(missing.err.begin(), missing.err.end(), '\n'), 1) << missing.err;
  EXPECT_FALSE(fs::exists(dir / "out"));
  // A recording too short for the test: the line says why.
  ASSERT_EQ(RunCli("synth configs/diagnose/fem5.json --out '" + (dir / "short").string() + "' --duration-s 1").exit_code, 0);
  const CliResult shortr = RunCli("diagnose configs/diagnose/fem5.json --recording '" + (dir / "short").string() + "' --out '" +
                                  (dir / "out").string() + "'");
  EXPECT_EQ(shortr.exit_code, 2);
  EXPECT_THAT(shortr.err, HasSubstr("held-out blocks"));
  EXPECT_FALSE(fs::exists(dir / "out"));
  // A candidate library naming an effect that does not exist.
  WriteFile(dir / "lib.json", R"({"format": "clothmpc-diagnose-candidates/1", "candidates": [{"plugin": "effect/dragg", "parameters": {"x": {"lower": 0, "upper": 1, "start": 0}}}]})");
  const CliResult lib = RunCli("diagnose configs/diagnose/fem5.json --recording '" + (dir / "short").string() + "' --out '" +
                               (dir / "out").string() + "' --candidates '" + (dir / "lib.json").string() + "'");
  EXPECT_EQ(lib.exit_code, 2);
  EXPECT_THAT(lib.err, HasSubstr("/candidates/0/plugin = \"effect/dragg\""));
  EXPECT_FALSE(fs::exists(dir / "out"));
  // --drive tcp on a recording without tcp.csv.
  const CliResult tcp = RunCli("diagnose configs/diagnose/fem5.json --recording '" + (dir / "short").string() + "' --out '" +
                               (dir / "out").string() + "' --drive tcp");
  EXPECT_EQ(tcp.exit_code, 2);
  EXPECT_THAT(tcp.err, HasSubstr("no tcp.csv"));
  // synth refuses a non-empty --out unless --force.
  const CliResult again = RunCli("synth configs/diagnose/fem5.json --out '" + (dir / "short").string() + "' --duration-s 1");
  EXPECT_EQ(again.exit_code, 2);
  EXPECT_THAT(again.err, HasSubstr("--force"));
  EXPECT_EQ(RunCli("synth configs/diagnose/fem5.json --out '" + (dir / "short").string() + "' --duration-s 1 --force").exit_code, 0);
  fs::remove_all(dir);
}

// A stiffness box written for the cloth (bending: up to 0.2125 m g L / h², which grows as the mesh
// gets finer) can lie almost wholly where the base cannot integrate the effect: the force is held
// over a step, and on the FEM SOM n 10 at Ts 20 ms bending diverges above about 0.1 N/m of a box
// up to 10 N/m. Before the rounds the box is cut where the base's replay starts to flutter
// (stable_upper). Checked by plain replays of the whole probe, not by the criterion the cut
// uses: at the cut value the replay stays within a centimetre of the data, at twice it does
// not. The Bullet SOM n 5 integrates the whole shear box, which stays as written.
TEST(DiagnoseBoxes, AStiffnessBoxEndsWhereTheBaseDiverges) {
  const fs::path dir = FreshDir("diagnose_stable_boxes");
  const std::string n10 = " --set /som/n_rows=10 --set /sensor/n_rows=10 --set /som/tolerance_percent=0.1";
  ASSERT_EQ(RunCli("synth configs/diagnose/fem5.json" + n10 + " --out '" + (dir / "rec").string() + "'").exit_code, 0);
  const CliResult d = RunCli("diagnose configs/diagnose/fem5.json" + n10 + " --recording '" + (dir / "rec").string() + "' --out '" +
                             (dir / "d").string() + "' --max-effects 0 --no-plot -j 2");
  ASSERT_EQ(d.exit_code, 0) << d.err;
  EXPECT_THAT(d.err, HasSubstr("effect/bending bending_stiffness_n_per_m: the box ends at"));
  const json boxes = ReadJson(dir / "d" / "diagnosis.json")["stable_boxes"];
  ASSERT_EQ(boxes.size(), 2u) << boxes;
  json bending;
  for (const json& b : boxes) {
    if (b["plugin"] == "effect/bending") bending = b;
  }
  ASSERT_FALSE(bending.is_null()) << boxes;
  const double upper = bending["upper"].get<double>(), box = bending["box_upper"].get<double>();
  EXPECT_LT(upper, box / 20) << bending;
  EXPECT_GT(upper, 0.0);
  // The start held, the cut value held, every value above the cut diverged.
  const std::vector<double> values = bending["values"];
  const std::vector<bool> diverged = bending["diverged"];
  ASSERT_EQ(values.size(), diverged.size());
  EXPECT_FALSE(diverged[0]);
  for (size_t i = 1; i < values.size(); ++i) EXPECT_EQ(diverged[i], values[i] > upper) << values[i] << " against the cut " << upper;
  auto replay_rmse = [&](double k, const std::string& name) {
    const CliResult r = RunCli("replay configs/diagnose/fem5.json" + n10 + " --set '/som/effects=[{\"plugin\": \"effect/bending\", " +
                               "\"bending_stiffness_n_per_m\": " + json(k).dump() + "}]' --recording '" + (dir / "rec").string() +
                               "' --no-horizon --out '" + (dir / name).string() + "'");
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return ReadJson(dir / name / "replay.json")["lower_corner_rmse_m"].get<double>();
  };
  EXPECT_LT(replay_rmse(upper, "at_cut"), 0.01);
  EXPECT_GT(replay_rmse(2 * upper, "twice_the_cut"), 0.03);
  // The Bullet base integrates the whole shear box: it stays as the library writes it.
  ASSERT_EQ(RunCli("synth configs/diagnose/bullet5.json --out '" + (dir / "brec").string() + "'").exit_code, 0);
  ASSERT_EQ(RunCli("diagnose configs/diagnose/bullet5.json --recording '" + (dir / "brec").string() + "' --out '" + (dir / "bd").string() +
                   "' --max-effects 0 --no-plot --quiet -j 2").exit_code, 0);
  for (const json& b : ReadJson(dir / "bd" / "diagnosis.json")["stable_boxes"]) {
    if (b["plugin"] != "effect/shear") continue;
    EXPECT_EQ(b["upper"], b["box_upper"]) << b;
    EXPECT_EQ(b["diverged"], json::array({false, false})) << b;
  }
  // A library whose stable_upper is not a boolean: one line with its pointer, exit 2, nothing written.
  WriteFile(dir / "lib.json", R"({"format": "clothmpc-diagnose-candidates/1", "candidates": [{"plugin": "effect/bending", "parameters": )"
                              R"({"bending_stiffness_n_per_m": {"lower": 0, "upper": 1, "start": 0, "stable_upper": "yes"}}}]})");
  const CliResult bad = RunCli("diagnose configs/diagnose/fem5.json --recording '" + (dir / "brec").string() + "' --out '" +
                               (dir / "bad").string() + "' --candidates '" + (dir / "lib.json").string() + "'");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_THAT(bad.err, HasSubstr("/candidates/0/parameters/bending_stiffness_n_per_m/stable_upper = \"yes\""));
  EXPECT_EQ(std::count(bad.err.begin(), bad.err.end(), '\n'), 1) << bad.err;
  EXPECT_FALSE(fs::exists(dir / "bad"));
  fs::remove_all(dir);
}

// -j N changes when, not what: the base's scan in parallel, round 1's scan points replayed while
// the base is fitted, the candidates fitted side by side. The diagnosis at -j 2 is the one at
// -j 1, number for number (only the wall times and the output folder differ).
TEST(DiagnoseParallel, TheSameDiagnosisAtJ1AndJ2) {
  const fs::path dir = FreshDir("diagnose_parallel");
  const std::string hidden = R"([{"plugin": "effect/hem_mass", "extra_mass_kg": 0.01}])";
  ASSERT_EQ(RunCli("synth configs/diagnose/fem5.json --out '" + (dir / "rec").string() + "' --seed 5 --set '/som/effects=" + hidden + "'")
                .exit_code, 0);
  json d[2];
  for (int j : {1, 2}) {
    const fs::path out = dir / ("j" + std::to_string(j));
    const CliResult r = RunCli("diagnose configs/diagnose/fem5.json --recording '" + (dir / "rec").string() + "' --out '" + out.string() +
                               "' --max-effects 1 --no-plot --quiet -j " + std::to_string(j));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    d[j - 1] = ReadJson(out / "diagnosis.json");
    d[j - 1].erase("augmented_config");
    for (json& round : d[j - 1]["rounds"]) {
      for (json& c : round["candidates"]) c.erase("wall_s");
    }
  }
  EXPECT_EQ(d[0], d[1]);
  EXPECT_FALSE(d[0]["effects"].empty()) << d[0]["verdict"];
  fs::remove_all(dir);
}

// A base that fits before it accuses: with the default re-fit (the library's refit_by_model,
// the FEM's damping alpha_per_s) a hidden drag on the same FEM is taken up by the base's own
// damping (both resist the cloth's velocity; on the probe, mostly along the normal), so drag is
// not named as missing: what the data can tell is "the base was under-damped". The fitted
// damping is above the config's 1.5 1/s and the re-fitted base is within 10 % of the oracle.
TEST(DiagnoseRefit, BaseDampingTakesUpAHiddenDrag) {
  const fs::path dir = FreshDir("diagnose_refit_drag");
  const std::string hidden = R"([{"plugin": "effect/drag", "linear_n_s_per_m3": 1.0, "quadratic_n_s2_per_m4": 1.0}])";
  ASSERT_EQ(RunCli("synth configs/diagnose/fem5.json --out '" + (dir / "rec").string() + "' --seed 7 --set '/som/effects=" + hidden + "'")
                .exit_code, 0);
  const CliResult d = RunCli("diagnose configs/diagnose/fem5.json --recording '" + (dir / "rec").string() + "' --out '" +
                             (dir / "d").string() + "' --max-effects 1 --no-plot --quiet");
  ASSERT_EQ(d.exit_code, 0) << d.err;
  const json j = ReadJson(dir / "d" / "diagnosis.json");
  EXPECT_EQ(j["refit_model"], json::array({"alpha_per_s"}));
  EXPECT_TRUE(j["effects"].empty()) << j["verdict"];
  EXPECT_GT(j["base_refit"]["alpha_per_s"].get<double>(), 1.5);
  const CliResult o = RunCli("diagnose configs/diagnose/fem5.json --set '/som/effects=" + hidden + "' --recording '" + (dir / "rec").string() +
                             "' --out '" + (dir / "o").string() + "' --max-effects 0 --no-plot --quiet --no-refit");
  ASSERT_EQ(o.exit_code, 0) << o.err;
  const double oracle = ReadJson(dir / "o" / "diagnosis.json")["heldout_rmse_before_m"]["mesh"];
  EXPECT_LE(j["heldout_rmse_before_m"]["mesh"].get<double>(), 1.1 * oracle);
  fs::remove_all(dir);
}

// The replay driven by the command: a recording whose mesh corners lag the command by 3 frames
// replays exactly with --drive mesh, and not with the (default) command drive.
TEST(DiagnoseReplay, CommandDriveSeesTheLagTheMeshDriveHides) {
  const fs::path dir = FreshDir("diagnose_drive");
  ASSERT_EQ(RunCli("synth configs/diagnose/fem5.json --out '" + (dir / "rec").string() +
                   "' --duration-s 2 --set '/sensor={\"plugin\": \"sensor/ideal\"}' --set '/som/effects=[{\"plugin\": \"effect/actuation_delay\", \"delay_s\": 0.06}]'")
                .exit_code, 0);
  const CliResult mesh = RunCli("replay configs/diagnose/fem5.json --recording '" + (dir / "rec").string() + "' --drive mesh --out '" + (dir / "m").string() + "'");
  const CliResult cmd = RunCli("replay configs/diagnose/fem5.json --recording '" + (dir / "rec").string() + "' --out '" + (dir / "c").string() + "'");
  ASSERT_EQ(mesh.exit_code, 0) << mesh.err;
  ASSERT_EQ(cmd.exit_code, 0) << cmd.err;
  const json m = ReadJson(dir / "m" / "replay.json"), c = ReadJson(dir / "c" / "replay.json");
  EXPECT_EQ(m["drive"], "mesh");
  EXPECT_EQ(c["drive"], "command");
  // The same FEM from the same (exact) frame 0 driven by the corners the cloth really had: the
  // model's own reproducibility (1e-6 m); by the command it leads the cloth by 60 ms.
  EXPECT_LT(m["mesh_rmse_m"].get<double>(), 1e-6);
  EXPECT_GT(c["mesh_rmse_m"].get<double>(), 1e-3);
  fs::remove_all(dir);
}

// Driven by the measured TCP (a recording with tcp.csv and no command, as the pack's
// 2021-06-23 session imported with --with-tcp), a lag between the drive and the mesh is the
// sensing's: the cloth cannot lag the arm that holds it. A hidden sensor latency is named as
// one, not as a command-to-mesh lag.
TEST(DiagnoseDrive, DrivenByTheTcpALagIsTheSensings) {
  const fs::path dir = FreshDir("diagnose_tcp_drive");
  const CliResult s = RunCli("synth configs/diagnose/fem5.json --out '" + (dir / "rec").string() +
                             "' --seed 3 --with-tcp --set '/som/effects=[{\"plugin\": \"effect/sensor_latency\", \"latency_s\": 0.1}]'");
  ASSERT_EQ(s.exit_code, 0) << s.err;
  fs::remove(dir / "rec" / "grasp.csv");
  const CliResult r = RunCli("diagnose configs/diagnose/fem5.json --recording '" + (dir / "rec").string() + "' --drive tcp --out '" +
                             (dir / "diag").string() + "' --max-effects 1 --no-plot --quiet --no-refit");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json d = ReadJson(dir / "diag" / "diagnosis.json");
  ExpectOnly(d, "effect/sensor_latency");
  ExpectNear(Fitted(d, "effect/sensor_latency", "latency_s"), 0.1, 0.15, 0.006, "latency");
  EXPECT_THAT(d["verdict"].get<std::string>(), Not(HasSubstr("command-to-mesh")));
  EXPECT_THAT(d["rounds"][0].dump(), HasSubstr("driven by the measured TCP"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace clothmpc::testing
