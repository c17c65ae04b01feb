#include "clothmpc/diagnose/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "clothmpc/common/atomic_file.h"
#include "clothmpc/common/error.h"
#include "clothmpc/runner/experiment.h"

namespace clothmpc::diagnose {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

double Skill(double model_mse, double baseline_mse) {
  return baseline_mse > 0 ? 1 - std::sqrt(model_mse / baseline_mse) : 0.0;
}

json Rmse(const Scores& s, const Dataset& data) {
  json per = json::array();
  for (size_t i = 0; i < data.names.size(); ++i) {
    const double m = s.heldout_corner_rmse_m[i], b = s.heldout_rigid_corner_rmse_m[i];
    per.push_back({{"recording", data.names[i]}, {"mesh", s.heldout_rmse_m[i]}, {"lower_corners", m},
                   {"rigid_lower_corners", b}, {"skill_vs_rigid", Skill(m * m, b * b)}});
  }
  return {{"mesh", std::sqrt(s.heldout_mse)}, {"lower_corners", std::sqrt(s.heldout_corner_mse)},
          {"rigid_lower_corners", std::sqrt(s.heldout_rigid_corner_mse)},
          {"skill_vs_rigid", Skill(s.heldout_corner_mse, s.heldout_rigid_corner_mse)},
          {"baseline", "rigid: each lower corner moves with its driving upper corner from frame 0's offset, on the same held-out frames"},
          {"per_recording", per}};
}

json Parameters(const Fit& f) {
  json p = json::object();
  for (size_t j = 0; j < f.slots.size(); ++j) p[f.slots[j].wrapped_name] = f.theta[static_cast<Eigen::Index>(j)];
  return p;
}

// The candidate's own entry as written into the config (its fitted keys and fixed ones).
json EffectOf(const Fit& f) {
  for (const json& e : f.entry["effects"]) {
    if (e.value("plugin", "") == f.plugin) return e;
  }
  return json::object();
}

// The effect `plugin` among the named ones of the final model (after the base's own).
json FinalEffect(const Diagnosis& d, const std::string& plugin) {
  const size_t from = d.base_entry.contains("effects") ? d.base_entry["effects"].size() : 0;
  const json effects = d.after.entry.contains("effects") ? d.after.entry["effects"] : json::array();
  for (size_t e = from; e < effects.size(); ++e) {
    if (effects[e].value("plugin", "") == plugin) return effects[e];
  }
  return json::object();
}

// The keys of effect `plugin` that fit `f` fitted (not its fixed ones, such as cloth_mass_kg).
std::vector<std::string> FittedKeys(const Fit& f, const std::string& plugin) {
  std::vector<std::string> keys;
  for (const Slot& sl : f.slots) {
    if (sl.effect >= 0 && f.entry["effects"][static_cast<size_t>(sl.effect)].value("plugin", "") == plugin) keys.push_back(sl.key);
  }
  return keys;
}

const MagnitudeRange* RangeNamed(const Diagnosis& d, const std::string& plugin) {
  for (const MagnitudeRange& r : d.ranges) {
    if (r.plugin == plugin) return &r;
  }
  return nullptr;
}

// The range of each fitted key of the effect: the final model's value times the range's factors.
json MagnitudeJson(const MagnitudeRange& r, const json& fitted_effect, const std::vector<std::string>& fitted_keys) {
  json keys = json::object();
  for (const std::string& k : fitted_keys) {
    const double v = fitted_effect.value(k, 0.0);
    keys[k] = {{"fitted", v}, {"low", std::min(v * r.low, v * r.high)}, {"high", std::max(v * r.low, v * r.high)}};
  }
  json profile = json::array();
  for (size_t i = 0; i < r.factors.size(); ++i) {
    profile.push_back({{"factor", r.factors[i]},
                       {"mse_ratio", std::isfinite(r.mse_ratio[i]) ? json(r.mse_ratio[i]) : json(nullptr)},
                       {"p_value", r.p_value[i]}});
  }
  return {{"factor_low", r.low}, {"factor_high", r.high}, {"low_open", r.low_open}, {"high_open", r.high_open},
          {"parameters", keys},
          {"rule", "the effect's fitted parameters scaled together by a factor, everything else held, scored on the held-out blocks: "
                   "a factor is excluded when the fit would be named against it (one-sided Wilcoxon p < alpha and a held-out MSE lower "
                   "by at least min_relative_improvement); the range is the run of factors not excluded around 1"},
          {"profile", profile}};
}

std::string Mm(double m) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.2f", m * 1e3);
  return buf;
}

}  // namespace

json AugmentedConfig(const runner::ValidatedConfig& cfg, const std::string& pointer, const json& entry) {
  // Building a config, not reading one: the diagnosed config is the resolved document with the
  // named effects on `pointer` and its paths made absolute (the one place of clothmpc diagnose
  // that edits the JSON of an experiment).
  json v = cfg.doc.value;
  runner::StripInjectedDisturbances(v);  // loading DIR/config.json injects them again
  json e = entry;
  if (e.contains("effects") && e["effects"].empty()) e.erase("effects");
  v[json::json_pointer(pointer)] = e;
  // The SOM's entry already holds the wind of /disturbances (as the diagnosis ran it).
  if (pointer == "/som" && v.contains("disturbances") && v["disturbances"].is_object()) v["disturbances"].erase("wind");
  v.erase("extends");
  // Paths relative to the config's folder must survive the move into DIR.
  if (v.contains("reference") && v["reference"].contains("trajectory") && v["reference"]["trajectory"].is_string()) {
    const fs::path p = v["reference"]["trajectory"].get<std::string>();
    if (p.is_relative()) v["reference"]["trajectory"] = fs::absolute(cfg.doc.DirOf("/reference/trajectory") / p).lexically_normal().string();
  }
  if (v.contains("plugin_path") && v["plugin_path"].is_array()) {
    for (size_t i = 0; i < v["plugin_path"].size(); ++i) {
      const fs::path p = v["plugin_path"][i].get<std::string>();
      if (p.is_relative()) v["plugin_path"][i] = fs::absolute(cfg.doc.DirOf("/plugin_path/" + std::to_string(i)) / p).lexically_normal().string();
    }
  }
  v["description"] = "clothmpc diagnose: " + cfg.doc.path.string() + " with the effects it named on " + pointer +
                     (v.value("description", "").empty() ? std::string() : " (was: " + v["description"].get<std::string>() + ")");
  return v;
}

json DiagnosisJson(const Diagnosis& d, const Dataset& data, const ReportInputs& in, const fs::path& out) {
  json j;
  j["format"] = "clothmpc-diagnosis/1";
  j["config"] = in.config_path.string();
  j["model_pointer"] = in.pointer;
  j["model"] = d.base_entry.value("plugin", "");
  j["candidates_file"] = in.candidates_file.string();
  json recs = json::array();
  for (size_t i = 0; i < data.names.size(); ++i) {
    const Eigen::Vector3d& o = data.command_offset_m[i];
    recs.push_back({{"recording", data.names[i]}, {"frames", data.recordings[i].num_frames()},
                    {"drive", runner::DriveName(data.drives[i])}, {"has_tcp", data.recordings[i].tcp.has_value()},
                    {"command_offset_m", {o[0], o[1], o[2]}}});
  }
  j["recordings"] = recs;
  j["holdout"] = in.holdout;
  j["block_s"] = in.block_s;
  j["heldout_blocks"] = data.num_heldout_blocks();
  j["noise_sigma_m"] = data.noise_sigma_m;
  j["noise_sigma_given"] = data.noise_given;
  j["model_ts_s"] = data.ts_s;
  j["frames_uniform_at_model_step"] = data.uniform_frames;
  j["cloth_scales"] = {{"mass_kg", d.scales.mass_kg}, {"width_m", d.scales.width_m}, {"cells", d.scales.cells}};
  json edges = json::array();
  for (const StableEdge& e : d.edges) {
    json rmse = json::array();
    for (double r : e.rmse_m) rmse.push_back(std::isfinite(r) ? json(r) : json(nullptr));
    edges.push_back({{"plugin", e.plugin}, {"parameter", e.key}, {"box_upper", e.box_upper}, {"upper", e.upper},
                     {"stretch_s", e.stretch_s}, {"diverged_above_acceleration_m_per_s2", e.limit_m_per_s2}, {"values", e.values}, {"rmse_m", rmse},
                     {"diverged", e.diverged}});
  }
  j["stable_boxes"] = edges;
  j["refit_model"] = d.refit_model;
  j["base_refit"] = Parameters(d.before);
  json effects = json::array(), rounds = json::array();
  for (const Round& r : d.rounds) {
    json cands = json::array();
    for (const Fit& f : r.fits) {
      cands.push_back({{"plugin", f.plugin}, {"parameters", Parameters(f)}, {"heldout_rmse_m", std::sqrt(f.scores.heldout_mse)},
                       {"fit_rmse_m", std::sqrt(f.scores.fit_mse)}, {"p_value", f.p_value},
                       {"relative_improvement", f.relative_improvement}, {"gap_fraction", f.gap_fraction},
                       {"penalised_score", std::isfinite(f.score) ? json(f.score) : json(nullptr)}, {"significant", f.significant},
                       {"predicts", f.predicted}, {"agrees", f.agrees}, {"evaluations", f.evaluations}, {"wall_s", f.wall_s},
                       {"verdict", f.verdict}});
    }
    json jr = {{"round", r.index}, {"located", r.located.summary}, {"current_heldout_rmse_m", std::sqrt(r.current.scores.heldout_mse)},
               {"candidates", cands}, {"named", r.name}, {"evidence", r.evidence}};
    bool was_dropped = false;
    if (r.winner >= 0) {
      for (const Dropped& x : d.dropped) was_dropped = was_dropped || x.plugin == r.fits[static_cast<size_t>(r.winner)].plugin;
    }
    if (r.winner >= 0 && was_dropped) {
      jr["winner"] = r.fits[static_cast<size_t>(r.winner)].plugin;
      jr["dropped"] = true;
    } else if (r.winner >= 0) {
      const Fit& w = r.fits[static_cast<size_t>(r.winner)];
      jr["winner"] = w.plugin;
      json effect = {{"plugin", w.plugin}, {"name", r.name}, {"round", r.index}, {"entry", EffectOf(w)},
                     {"fitted_parameters", Parameters(w)}};
      const MagnitudeRange* range = RangeNamed(d, w.plugin);
      if (range != nullptr) effect["magnitude"] = MagnitudeJson(*range, FinalEffect(d, w.plugin), FittedKeys(w, w.plugin));
      effect["evidence"] = {{"text", r.evidence}, {"agrees", w.agrees}, {"p_value", w.p_value},
                                       {"heldout_rmse_before_m", std::sqrt(r.current.scores.heldout_mse)},
                                       {"heldout_rmse_after_m", std::sqrt(w.scores.heldout_mse)},
                                       {"relative_improvement", w.relative_improvement}, {"gap_fraction", w.gap_fraction},
                                       {"features", r.located.summary["features"]}};
      effects.push_back(effect);
    } else {
      jr["winner"] = nullptr;
    }
    rounds.push_back(jr);
  }
  j["effects"] = effects;
  json dropped = json::array();
  for (const Dropped& x : d.dropped) dropped.push_back({{"plugin", x.plugin}, {"verdict", x.verdict}});
  j["dropped"] = dropped;
  j["verdict"] = effects.empty() ? "no significant missing effect" : [&] {
    std::string s;
    for (const json& e : effects) s += (s.empty() ? "" : ", then ") + e["name"].get<std::string>();
    return s;
  }();
  j["heldout_rmse_before_m"] = Rmse(d.before.scores, data);
  j["heldout_rmse_after_m"] = Rmse(d.after.scores, data);
  j["augmented_config"] = (out / "augmented_config.json").string();
  j["rounds"] = rounds;
  return j;
}

void WriteDiagnosis(const fs::path& out, const Diagnosis& d, const Dataset& data, const runner::ValidatedConfig& cfg,
                    const ReportInputs& in) {
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) throw RuntimeError(out.string() + ": cannot create folder: " + ec.message());
  WriteFileAtomically(out / "augmented_config.json", AugmentedConfig(cfg, in.pointer, d.after.entry).dump(2) + "\n");
  std::ostringstream fits;
  fits << "round,plugin,heldout_rmse_m,p_value,relative_improvement,gap_fraction,significant,winner\n";
  for (const Round& r : d.rounds) {
    WriteLocateData(out, "round" + std::to_string(r.index) + "_", r.located);
    for (size_t i = 0; i < r.fits.size(); ++i) {
      const Fit& f = r.fits[i];
      fits << r.index << "," << f.plugin << "," << std::sqrt(f.scores.heldout_mse) << "," << f.p_value << "," << f.relative_improvement
           << "," << f.gap_fraction << "," << (f.significant ? 1 : 0) << "," << (static_cast<int>(i) == r.winner ? 1 : 0) << "\n";
    }
  }
  WriteFileAtomically(out / "fits.csv", fits.str());
  std::ostringstream rm;
  rm << "recording,mesh_before_m,mesh_after_m,lower_corners_before_m,lower_corners_after_m\n";
  for (size_t i = 0; i < data.names.size(); ++i) {
    rm << data.names[i] << "," << d.before.scores.heldout_rmse_m[i] << "," << d.after.scores.heldout_rmse_m[i] << ","
       << d.before.scores.heldout_corner_rmse_m[i] << "," << d.after.scores.heldout_corner_rmse_m[i] << "\n";
  }
  rm << "all," << std::sqrt(d.before.scores.heldout_mse) << "," << std::sqrt(d.after.scores.heldout_mse) << ","
     << std::sqrt(d.before.scores.heldout_corner_mse) << "," << std::sqrt(d.after.scores.heldout_corner_mse) << "\n";
  WriteFileAtomically(out / "rmse.csv", rm.str());
  WriteFileAtomically(out / "diagnosis.json", DiagnosisJson(d, data, in, out).dump(2) + "\n");
}

std::string DiagnosisText(const Diagnosis& d, const Dataset& data, const ReportInputs& in, const fs::path& out) {
  std::ostringstream o;
  char buf[400];
  std::snprintf(buf, sizeof(buf), "clothmpc diagnose %s: %s %s %dx%d, %zu recording(s), held-out %s (%d blocks of %.2f s), noise sigma %.2f mm\n",
                in.config_path.string().c_str(), in.pointer.c_str(), d.base_entry.value("plugin", "").c_str(), data.grid.n_rows,
                data.grid.n_cols, data.names.size(), in.holdout.c_str(), data.num_heldout_blocks(), in.block_s, data.noise_sigma_m * 1e3);
  o << buf;
  for (size_t i = 0; i < data.names.size(); ++i) {
    o << "  " << data.names[i] << ": " << data.recordings[i].num_frames() << " frames, driven by "
      << runner::DriveName(data.drives[i]) << (data.recordings[i].tcp ? ", tcp.csv" : "") << "\n";
  }
  for (const StableEdge& e : d.edges) {
    if (e.upper == e.box_upper) continue;
    std::snprintf(buf, sizeof(buf), "  box of %s %s: up to %.4g, not %.4g (the base's replay diverges above it: stable_upper)\n",
                  e.plugin.c_str(), e.key.c_str(), e.upper, e.box_upper);
    o << buf;
  }
  for (const Round& r : d.rounds) {
    o << "round " << r.index << ": where the current model (held-out RMSE " << Mm(std::sqrt(r.current.scores.heldout_mse))
      << " mm) disagrees\n" << LocateText(r.located);
    o << "  candidates, ranked by penalised held-out score:\n";
    for (size_t i = 0; i < r.fits.size(); ++i) {
      const Fit& f = r.fits[i];
      std::string agrees;
      for (const std::string& a : f.agrees) agrees += (agrees.empty() ? "" : ",") + a;
      std::snprintf(buf, sizeof(buf), "  %s %-28s held-out %7s mm  p %-8.3g MSE %+6.1f %%  %-15s agrees: %s\n",
                    static_cast<int>(i) == r.winner ? "*" : " ", f.plugin.c_str(), Mm(std::sqrt(f.scores.heldout_mse)).c_str(), f.p_value,
                    -100 * f.relative_improvement, f.significant ? "significant" : "-", agrees.empty() ? "-" : agrees.c_str());
      o << buf;
    }
    o << "  named: " << r.name << "\n  why: " << r.evidence << "\n";
  }
  if (d.rounds.empty() || d.rounds.back().winner >= 0) {
    o << "stopped at --max-effects " << d.rounds.size() << "\n";
  }
  for (const Dropped& x : d.dropped) o << "dropped " << x.plugin << ": not significant given the others (" << x.verdict << ")\n";
  o << "held-out RMSE before -> after [mm]:\n";
  std::snprintf(buf, sizeof(buf), "  %-32s %8s %8s   %14s %8s\n", "recording", "mesh", "after", "lower corners", "after");
  o << buf;
  for (size_t i = 0; i < data.names.size(); ++i) {
    std::snprintf(buf, sizeof(buf), "  %-32s %8s %8s   %14s %8s\n", data.names[i].c_str(), Mm(d.before.scores.heldout_rmse_m[i]).c_str(),
                  Mm(d.after.scores.heldout_rmse_m[i]).c_str(), Mm(d.before.scores.heldout_corner_rmse_m[i]).c_str(),
                  Mm(d.after.scores.heldout_corner_rmse_m[i]).c_str());
    o << buf;
  }
  std::snprintf(buf, sizeof(buf), "  %-32s %8s %8s   %14s %8s\n", "all", Mm(std::sqrt(d.before.scores.heldout_mse)).c_str(),
                Mm(std::sqrt(d.after.scores.heldout_mse)).c_str(), Mm(std::sqrt(d.before.scores.heldout_corner_mse)).c_str(),
                Mm(std::sqrt(d.after.scores.heldout_corner_mse)).c_str());
  o << buf;
  {
    const Scores& b = d.before.scores;
    const Scores& a = d.after.scores;
    const double skill_b = Skill(b.heldout_corner_mse, b.heldout_rigid_corner_mse);
    const double skill_a = Skill(a.heldout_corner_mse, a.heldout_rigid_corner_mse);
    std::snprintf(buf, sizeof(buf),
                  "no-model baseline (lower corners rigid with the grasp, same held-out frames): %s mm; skill %+.2f -> %+.2f%s\n",
                  Mm(std::sqrt(b.heldout_rigid_corner_mse)).c_str(), skill_b, skill_a,
                  skill_a > 0 ? "" : " (the model does NOT beat it)");
    o << buf;
  }
  if (!d.ranges.empty()) {
    o << "how sure each magnitude is (the values the workflow's rules cannot tell from the fit on the held-out blocks, everything else held):\n";
    for (const MagnitudeRange& r : d.ranges) {
      const json e = FinalEffect(d, r.plugin);
      for (const std::string& key : FittedKeys(d.after, r.plugin)) {
        // A negative value (a sag upwards, a wind towards -y) turns the factors' ends around.
        const double v = e.value(key, 0.0), a = std::min(v * r.low, v * r.high), b = std::max(v * r.low, v * r.high);
        const bool a_open = v < 0 ? r.high_open : r.low_open, b_open = v < 0 ? r.low_open : r.high_open;
        std::snprintf(buf, sizeof(buf), "  %s.%s = %.4g, the data support %s%.4g to %.4g%s (x%.2f to x%.2f)\n", r.plugin.c_str(),
                      key.c_str(), v, a_open ? "<= " : "", a, b, b_open ? " or more" : "", r.low, r.high);
        o << buf;
      }
    }
  }
  o << "augmented config: " << (out / "augmented_config.json").string() << "\n";
  return o.str();
}

}  // namespace clothmpc::diagnose
