// Decide and Choose (decide.h): the significance rules of docs/discrepancy.md.
#include "decide.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include "clothmpc/diagnose/stats.h"

namespace clothmpc::diagnose {
namespace {

using nlohmann::json;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string Fmt(const char* fmt, double a, double b = 0, double c = 0, double d = 0) {
  char buf[256];
  std::snprintf(buf, sizeof(buf), fmt, a, b, c, d);
  return buf;
}

}  // namespace

void Decide(const Fit& current, Fit& f, const Dataset& data, const DecisionSettings& s, const Located& located) {
  const Scores &b = current.scores, &c = f.scores;
  std::vector<double> before, after;
  int better = 0;
  for (size_t k = 0; k < data.blocks.size(); ++k) {
    if (!data.blocks[k].heldout) continue;
    before.push_back(b.block_mse[k]);
    after.push_back(c.finite ? c.block_mse[k] : std::numeric_limits<double>::infinity());
    better += after.back() < before.back() ? 1 : 0;
  }
  const double floor = 3 * data.noise_sigma_m * data.noise_sigma_m;
  f.p_value = c.finite ? WilcoxonSignedRankP(before, after) : 1.0;
  f.relative_improvement = c.finite ? 1 - c.heldout_mse / b.heldout_mse : -1;
  f.gap_fraction = b.heldout_mse > 1.1 * floor && c.finite ? (b.heldout_mse - c.heldout_mse) / (b.heldout_mse - floor) : 0.0;
  f.score = c.finite ? std::log(c.heldout_mse) + s.complexity_penalty * f.effect_params : std::numeric_limits<double>::infinity();
  const double base_score = std::log(b.heldout_mse);
  std::vector<std::string> fails;
  if (!c.finite) fails.push_back("the fit diverged");
  if (f.p_value >= s.alpha) fails.push_back(Fmt("Wilcoxon p = %.3g >= %.3g", f.p_value, s.alpha));
  if (f.relative_improvement < s.min_relative_improvement) {
    fails.push_back(Fmt("held-out MSE %+.1f %% (needs -%.0f %%)", -100 * f.relative_improvement, 100 * s.min_relative_improvement));
  }
  if (f.gap_fraction < s.min_gap_fraction) {
    fails.push_back(Fmt("closes %.0f %% of the gap above the noise floor (needs %.0f %%)", 100 * f.gap_fraction, 100 * s.min_gap_fraction));
  }
  if (!(f.score < base_score)) fails.push_back("not better after the complexity penalty");
  f.significant = fails.empty();
  f.agrees.clear();
  for (const std::string& p : f.predicted) {
    if (located.present.count(p)) f.agrees.push_back(p);
  }
  char buf[320];
  std::snprintf(buf, sizeof(buf), "held-out RMSE %.2f -> %.2f mm, %d of %zu held-out blocks better, Wilcoxon p = %.3g, "
                "closes %.0f %% of the gap above the noise floor",
                std::sqrt(b.heldout_mse) * 1e3, std::sqrt(c.finite ? c.heldout_mse : kNaN) * 1e3, better, before.size(), f.p_value,
                100 * f.gap_fraction);
  f.verdict = buf;
  if (!f.significant) {
    f.verdict += "; not significant:";
    for (size_t i = 0; i < fails.size(); ++i) f.verdict += (i ? "; " : " ") + fails[i];
  }
}

namespace {

std::string ParamText(const Fit& f) {
  std::string s;
  for (size_t j = 0; j < f.slots.size(); ++j) {
    s += (s.empty() ? "" : ", ") + f.slots[j].wrapped_name + " = " + Fmt("%.4g", f.theta[static_cast<Eigen::Index>(j)]);
  }
  return s;
}

}  // namespace

bool IsLag(const std::string& plugin) { return plugin == "effect/actuation_delay" || plugin == "effect/sensor_latency"; }

// The fitted lag of a lag candidate (its own parameter: the last slot).
double FittedLag(const Fit& f) { return f.theta.size() > 0 ? f.theta[f.theta.size() - 1] : 0.0; }

void Choose(Round& round, const Dataset& data, const DecisionSettings& s) {
  std::vector<int> sig;
  for (size_t i = 0; i < round.fits.size(); ++i) {
    if (round.fits[i].significant) sig.push_back(static_cast<int>(i));
  }
  if (sig.empty()) {
    round.name = "no significant missing effect";
    const Fit* best = round.fits.empty() ? nullptr : &round.fits[0];
    round.evidence = "no candidate passed the test against the current model";
    if (best != nullptr) round.evidence += " (best: " + best->plugin + ", " + best->verdict + ")";
    return;
  }
  // fits are sorted by score: the tie group of the best; features decide inside it.
  const double best_score = round.fits[static_cast<size_t>(sig[0])].score;
  int pick = sig[0];
  for (int i : sig) {
    if (round.fits[static_cast<size_t>(i)].score > best_score + s.tie_tolerance) break;
    if (!round.fits[static_cast<size_t>(i)].agrees.empty()) {
      pick = i;
      break;
    }
  }
  std::string lag_note, pick_reason;
  if (pick != sig[0]) pick_reason = "within the tie tolerance of " + round.fits[static_cast<size_t>(sig[0])].plugin + ", chosen because its located features agree";
  Fit* w = &round.fits[static_cast<size_t>(pick)];
  if (IsLag(w->plugin)) {
    const std::string other = w->plugin == "effect/actuation_delay" ? "effect/sensor_latency" : "effect/actuation_delay";
    int oi = -1;
    for (size_t i = 0; i < round.fits.size(); ++i) {
      if (round.fits[i].plugin == other) oi = static_cast<int>(i);
    }
    const bool tie = oi >= 0 && round.fits[static_cast<size_t>(oi)].scores.heldout_mse <= w->scores.heldout_mse * (1 + s.lag_tie_tolerance);
    if (data.driven_by_tcp()) {
      // The model is driven by the measured arm: the cloth cannot lag the arm that holds it
      // (an actuation delay of the TCP is not a physical effect), so a lag between the drive
      // and the mesh is the sensing's.
      const std::string want = "effect/sensor_latency";
      if (want != w->plugin && oi >= 0 && round.fits[static_cast<size_t>(oi)].significant) {
        pick = oi;
        w = &round.fits[static_cast<size_t>(pick)];
        pick_reason = "";
      }
      lag_note = want == w->plugin
                     ? std::string("; the model is driven by the measured TCP, which the cloth cannot lag, so the fitted ") +
                           Fmt("%.1f ms", FittedLag(*w) * 1e3) + " lag is the sensing's (sensor latency)"
                     : std::string("; the model is driven by the measured TCP, so a lag would be the sensing's, but "
                                   "effect/sensor_latency was not significant");
    } else if (data.all_have_tcp && round.located.has_tcp_lags) {
      // With the measured arm path: a lag between command and arm is the robot's (actuation
      // delay); a lag between the arm and the mesh is the sensing's (sensor latency).
      const double lag = FittedLag(*w), robot = round.located.lag_command_to_tcp_s;
      const std::string want = robot >= 0.5 * lag ? "effect/actuation_delay" : "effect/sensor_latency";
      if (want != w->plugin && oi >= 0 && round.fits[static_cast<size_t>(oi)].significant) {
        pick = oi;  // the measured arm path outweighs a few per cent of fit
        w = &round.fits[static_cast<size_t>(pick)];
        pick_reason = "";
      }
      lag_note = Fmt("; tcp.csv tells the two lags apart: the arm trails the command by %.1f ms and the mesh trails the arm by %.1f ms "
                     "(cross-correlation), so the fitted %.1f ms lag is ",
                     robot * 1e3, round.located.lag_tcp_to_mesh_s * 1e3, FittedLag(*w) * 1e3) +
                 (want != w->plugin ? std::string("not split as tcp.csv suggests: ") + want + " was not significant"
                  : w->plugin == "effect/actuation_delay" ? std::string("the robot's (actuation delay)")
                                                          : std::string("the sensing's (sensor latency)"));
    } else {
      // Without a measured arm path the two lags give the same data: whichever fits better,
      // it is a lag between command and mesh, and is named that.
      round.name = "command-to-mesh lag";
      lag_note = std::string("; with only the mesh and the command an actuation delay and a sensor latency give the same data") +
                 (tie ? " (their held-out MSE within " + Fmt("%.0f %%", 100 * s.lag_tie_tolerance) + ")" : std::string()) +
                 ", so this is a command-to-mesh lag of " + Fmt("%.1f ms", FittedLag(*w) * 1e3) +
                 " that cannot be split into the two without a measured robot path (tcp.csv); " + w->plugin + " (the better fit) is written into the config";
    }
  }
  round.winner = pick;
  if (round.name.empty()) round.name = w->label + " (" + w->plugin + ")";
  std::string ev = w->plugin + ": " + w->verdict + "; fitted " + ParamText(*w);
  if (w->agrees.empty()) {
    ev += "; no located feature that it predicts was found";
  } else {
    ev += "; located features that agree:";
    for (const std::string& a : w->agrees) {
      ev += " " + a + " (" + round.located.summary["features"][a]["why"].get<std::string>() + ")";
    }
  }
  if (!pick_reason.empty()) ev += "; " + pick_reason;
  for (int i : sig) {
    if (i != pick) {
      ev += "; runner-up " + round.fits[static_cast<size_t>(i)].plugin + Fmt(" (held-out RMSE %.2f mm)", std::sqrt(round.fits[static_cast<size_t>(i)].scores.heldout_mse) * 1e3);
      break;
    }
  }
  round.evidence = ev + lag_note;
}

}  // namespace clothmpc::diagnose
