#include "stability.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "clothmpc/common/error.h"

namespace clothmpc::diagnose {

using nlohmann::json;

json EffectEntry(const Candidate& c, double cloth_mass_kg) {
  json e = {{"plugin", c.plugin}};
  for (auto it = c.fixed.begin(); it != c.fixed.end(); ++it) {
    e[it.key()] = it.value() == "auto" && it.key() == "cloth_mass_kg" ? json(cloth_mass_kg) : it.value();
  }
  for (const FreeParameter& p : c.params) e[p.name] = p.start;
  return e;
}

namespace {

// The first kStabilityStretchS of recording 0, resampled at the model's step (one step per
// frame, so that a flutter at the step is seen in the frames; the frames are interpolated, which
// is harmless for a probe of the model's own motion).
recording::Recording Stretch(const recording::Recording& r, double ts_s) {
  return recording::Resample(r, ts_s, r.t_s.front(), std::min(r.t_s.back(), r.t_s.front() + kStabilityStretchS));
}

// The base with candidate c's parameter `key` at `value` replayed on the stretch, stopped at
// the first frame whose acceleration is beyond the limit: the mesh RMSE over the frames
// replayed, and whether it diverged (crossed the limit, refused the value, or a non-finite state).
struct Probe {
  double rmse_m = 0;
  bool diverged = false;
};
Probe StretchProbe(const runner::ValidatedConfig& cfg, const Dataset& data, const DiagnoseOptions& opt, const json& base,
                   const Candidate& c, const std::string& key, double value, const recording::Recording& stretch) {
  json entry = base;
  if (!entry.contains("effects")) entry["effects"] = json::array();
  json effect = EffectEntry(c, opt.cloth_mass_kg);
  effect[key] = value;
  entry["effects"].push_back(effect);
  try {
    const std::unique_ptr<loader::ModelComponent> model =
        runner::CreateModel(cfg, opt.pointer, data.ts_s, entry, runner::ParseExperimentSpec(cfg.doc).seed);
    runner::ReplayOptions o;
    o.tcp_offset_m = data.tcp_offset_m;
    o.start = data.start;
    o.drive = data.drives[0];
    o.stop_above_acceleration_m_per_s2 = kDivergedAccelerationM_per_s2;
    const runner::ReplayResult r = runner::Replay(*model, stretch, o);
    const double mse = MeshSquaredError(r).mean();
    if (!std::isfinite(mse)) return {std::numeric_limits<double>::infinity(), true};
    return {std::sqrt(mse), r.stopped};
  } catch (const RuntimeError&) {
    return {std::numeric_limits<double>::infinity(), true};
  }
}

}  // namespace

Library StableBoxes(const runner::ValidatedConfig& cfg, const Dataset& data, const Library& lib, const DiagnoseOptions& opt,
                    const json& base, learn::ThreadPool& pool, std::vector<StableEdge>& edges) {
  Library out = lib;
  struct Job {
    size_t candidate, param;
  };
  std::vector<Job> jobs;
  for (size_t i = 0; i < lib.candidates.size(); ++i) {
    for (size_t j = 0; j < lib.candidates[i].params.size(); ++j) {
      if (lib.candidates[i].params[j].stable_upper) jobs.push_back({i, j});
    }
  }
  if (jobs.empty() || data.recordings.empty()) return out;
  const recording::Recording stretch = Stretch(data.recordings[0], data.ts_s);
  std::vector<StableEdge> found(jobs.size());
  pool.ForEach(static_cast<int>(jobs.size()), [&](int k, int) {
    const Candidate& c = lib.candidates[jobs[static_cast<size_t>(k)].candidate];
    const FreeParameter& p = c.params[jobs[static_cast<size_t>(k)].param];
    StableEdge& e = found[static_cast<size_t>(k)];
    e.plugin = c.plugin, e.key = p.name, e.box_upper = p.upper, e.upper = p.upper;
    e.stretch_s = stretch.t_s.back() - stretch.t_s.front(), e.limit_m_per_s2 = kDivergedAccelerationM_per_s2;
    auto holds = [&](double v) {
      const Probe pr = StretchProbe(cfg, data, opt, base, c, p.name, v, stretch);
      e.values.push_back(v), e.rmse_m.push_back(pr.rmse_m), e.diverged.push_back(pr.diverged);
      return !pr.diverged;
    };
    if (!holds(p.start) || holds(p.upper)) return;
    // Halve down to a value that holds (never below the start or the lower end, which the
    // box must keep), then bisect geometrically between it and the last one that diverged.
    const double floor = std::max(p.lower, p.start);
    double diverged = p.upper, held = std::numeric_limits<double>::quiet_NaN();
    for (int halvings = 1; halvings <= 12; ++halvings) {
      const double v = p.upper * std::pow(0.5, halvings);
      if (v <= floor) break;
      if (holds(v)) {
        held = v;
        break;
      }
      diverged = v;
    }
    if (std::isnan(held)) return;  // nothing above the floor held: the box stays, and the report says why
    for (int i = 0; i < 3; ++i) {
      const double m = std::sqrt(held * diverged);
      if (holds(m)) {
        held = m;
      } else {
        diverged = m;
      }
    }
    e.upper = held;
  });
  for (size_t k = 0; k < jobs.size(); ++k) {
    out.candidates[jobs[k].candidate].params[jobs[k].param].upper = found[k].upper;
    if (opt.progress) {
      const StableEdge& e = found[k];
      char buf[320];
      if (e.diverged[0]) {
        std::snprintf(buf, sizeof(buf),
                      "diagnose: %s %s: the base itself accelerates beyond %.0f m/s^2 within the first %.1f s; no edge tested, the box stays\n",
                      e.plugin.c_str(), e.key.c_str(), e.limit_m_per_s2, e.stretch_s);
      } else if (e.upper == e.box_upper && e.diverged.back()) {
        std::snprintf(buf, sizeof(buf), "diagnose: %s %s: the base's replay diverges at every value tried down to %.4g; the box stays\n",
                      e.plugin.c_str(), e.key.c_str(), e.values.back());
      } else if (e.upper == e.box_upper) {
        std::snprintf(buf, sizeof(buf), "diagnose: %s %s: the base integrates the whole box (up to %.4g; mesh %.1f mm off over %.1f s)\n",
                      e.plugin.c_str(), e.key.c_str(), e.box_upper, e.rmse_m[1] * 1e3, e.stretch_s);
      } else {
        std::snprintf(buf, sizeof(buf),
                      "diagnose: %s %s: the box ends at %.4g, not %.4g: above it the base's replay diverges (its mesh accelerates beyond "
                      "%.0f m/s^2 within the first %.1f s)\n",
                      e.plugin.c_str(), e.key.c_str(), e.upper, e.box_upper, e.limit_m_per_s2, e.stretch_s);
      }
      *opt.progress << buf;
    }
  }
  edges = std::move(found);
  return out;
}

}  // namespace clothmpc::diagnose
