// observer/wma: the weighted moving average, one of the filters the authors compared in the
// real setup (paper Sec. IV-C): y_f(k) = Σ_i w_i y(k-i) / Σ_i w_i, weights newest first.
#include <cmath>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "clothmpc/observers/moving_average.h"

namespace clothmpc::observers {
namespace {

sdk::OptionTable Options() {
  return MovingAverageOptions("observer/wma",
                              "Weighted moving average of the node positions over the last "
                              "len(weights) measurements (fewer at the start, normalised by the "
                              "weights present)")
      .Numbers("weights", nlohmann::json::array({3, 2, 1}), "",
               "weight of the newest, second newest, ... measurement; normalised to sum 1; "
               "the first must be > 0")
      .Items(1, 1000).Min(0)
      .Expect("an array of 1 to 1000 numbers >= 0, newest first, the first > 0",
              "a number >= 0");
}

MovingAverage FromEntry(const sdk::Entry& read) {
  // The newest measurement must count: a rule on the first item that the table's per-item
  // range cannot state, checked first as the items are read in order.
  if (read.Has("weights")) {
    const nlohmann::json& v = read.Raw("weights");
    if (v.is_array() && !v.empty() && v.size() <= 1000 &&
        !(v[0].is_number() && std::isfinite(v[0].get<double>()) && v[0].get<double>() > 0)) {
      read.Fail("weights/0", v[0], "a number > 0 (the newest measurement must count)");
    }
  }
  std::vector<double> weights = read.Numbers("weights");
  // Normalised once: the weights sum to 1 over a full window (MovingAverage renormalises while
  // the window fills).
  double total = 0;
  for (double w : weights) total += w;
  for (double& w : weights) w /= total;
  return MovingAverage::Window(std::move(weights));
}

}  // namespace
}  // namespace clothmpc::observers

CLOTHMPC_EXPORT_MOVING_AVERAGE(clothmpc::observers::Options, clothmpc::observers::FromEntry,
    "0.1.0",
    "weighted moving average of the measured node positions (weights "
    "newest first, normalised)")
