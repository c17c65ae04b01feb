// RangeOf (magnitude.h): the magnitude profile of a named effect.
#include "magnitude.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "clothmpc/common/error.h"
#include "clothmpc/diagnose/stats.h"

namespace clothmpc::diagnose {

// The profile of one named effect's magnitude (MagnitudeRange): its own slots of the final
// model `final_fit` scaled by each factor of a grid from 1/4 to 4, every other value held,
// each scored on the held-out blocks and judged by the naming rules against the fit.
MagnitudeRange RangeOf(const runner::ValidatedConfig& cfg, const Dataset& data, const DiagnoseOptions& opt, const Fit& final_fit,
                       int effect, const DecisionSettings& settings, learn::ThreadPool& pool) {
  MagnitudeRange range;
  range.plugin = final_fit.entry["effects"][static_cast<size_t>(effect)]["plugin"].get<std::string>();
  range.factors = {0.25, 0.4, 0.55, 0.7, 0.8, 0.9, 1.0, 1.1, 1.25, 1.43, 1.8, 2.5, 4.0};
  const size_t one = 6;  // the factor 1: the fit itself
  const uint64_t seed = runner::ParseExperimentSpec(cfg.doc).seed;
  std::vector<std::unique_ptr<loader::ModelComponent>> models;
  for (int w = 0; w < std::max(1, pool.num_workers()); ++w) {
    models.push_back(runner::CreateModel(cfg, opt.pointer, data.ts_s, final_fit.entry, seed));
  }
  const std::vector<std::string> names = models[0]->ParamNames();
  Eigen::VectorXd full = models[0]->Params();
  std::vector<Eigen::Index> own;
  for (size_t j = 0; j < final_fit.slots.size(); ++j) {
    const auto it = std::find(names.begin(), names.end(), final_fit.slots[j].wrapped_name);
    if (it == names.end()) throw InputError(models[0]->name() + " has no parameter " + final_fit.slots[j].wrapped_name);
    const Eigen::Index k = static_cast<Eigen::Index>(it - names.begin());
    full[k] = final_fit.theta[static_cast<Eigen::Index>(j)];
    if (final_fit.slots[j].effect == effect) own.push_back(k);
  }
  std::vector<Scores> scored(range.factors.size());
  pool.ForEach(static_cast<int>(range.factors.size()), [&](int i, int w) {
    if (static_cast<size_t>(i) == one) {
      scored[one] = final_fit.scores;
      return;
    }
    Eigen::VectorXd p = full;
    for (Eigen::Index k : own) p[k] *= range.factors[static_cast<size_t>(i)];
    try {
      loader::ModelComponent& m = *models[static_cast<size_t>(w)];
      m.SetParams(p);
      scored[static_cast<size_t>(i)] = Score(data, ReplayAll(m, data));
    } catch (const RuntimeError&) {
      scored[static_cast<size_t>(i)].finite = false;  // the model refused the value or diverged: excluded
    }
  });
  auto heldout_blocks = [&](const Scores& s) {
    std::vector<double> mse;
    for (size_t k = 0; k < data.blocks.size(); ++k) {
      if (data.blocks[k].heldout) mse.push_back(s.block_mse[k]);
    }
    return mse;
  };
  const Scores& fit = scored[one];
  const std::vector<double> fitted_heldout = heldout_blocks(fit);
  std::vector<bool> consistent(range.factors.size());
  const double edge = 1 / (1 - settings.min_relative_improvement);  // the MSE ratio at which the fit would be named
  for (size_t i = 0; i < range.factors.size(); ++i) {
    const Scores& s = scored[i];
    double ratio = std::numeric_limits<double>::infinity(), p = 0;
    if (s.finite) {
      ratio = s.heldout_mse / fit.heldout_mse;
      p = WilcoxonSignedRankP(heldout_blocks(s), fitted_heldout);
    }
    range.mse_ratio.push_back(ratio);
    range.p_value.push_back(p);
    consistent[i] = i == one || p >= settings.alpha || ratio < edge;
  }
  // Walk out from 1 to the first excluded factor; the end lies where the MSE ratio crosses the
  // edge between the last consistent factor and it (at the excluded one if it does not).
  auto end_between = [&](size_t in, size_t out) {
    const double r_in = range.mse_ratio[in], r_out = range.mse_ratio[out];
    if (!std::isfinite(r_out) || r_out <= edge || r_in >= edge) return range.factors[out];
    const double a = (edge - r_in) / (r_out - r_in);
    return range.factors[in] + a * (range.factors[out] - range.factors[in]);
  };
  size_t lo = one, hi = one;
  while (lo > 0 && consistent[lo - 1]) --lo;
  while (hi + 1 < range.factors.size() && consistent[hi + 1]) ++hi;
  range.low_open = lo == 0, range.high_open = hi + 1 == range.factors.size();
  range.low = range.low_open ? range.factors.front() : end_between(lo, lo - 1);
  range.high = range.high_open ? range.factors.back() : end_between(hi, hi + 1);
  return range;
}

}  // namespace clothmpc::diagnose
