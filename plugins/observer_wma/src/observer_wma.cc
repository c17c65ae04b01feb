// observer/wma: the weighted moving average, one of the filters the authors compared in the
// real setup (paper Sec. IV-C): y_f(k) = Σ_i w_i y(k-i) / Σ_i w_i, weights newest first.
#include <cmath>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "clothmpc/observers/entry_reader.h"
#include "clothmpc/observers/moving_average.h"
#include "clothmpc/sdk/plugin.h"

namespace clothmpc::observers {
namespace {

constexpr const char* kName = "observer/wma";

constexpr const char* kSchema = R"json({
  "type": "object",
  "description": "Weighted moving average of the node positions over the last len(weights) measurements (fewer at the start, normalised by the weights present); velocities are the backward difference of the filtered positions over the capture times.",
  "properties": {
    "weights": {"type": "array", "items": {"type": "number", "minimum": 0}, "minItems": 1,
      "maxItems": 1000, "default": [3, 2, 1],
      "description": "weight of the newest, second newest, ... measurement; normalised to sum 1; the first must be > 0"}
  }
})json";

MovingAverage FromEntry(const nlohmann::json& config) {
  const EntryReader read(kName, config, {"weights"});
  std::vector<double> weights = {3.0, 2.0, 1.0};
  if (read.Has("weights")) {
    const nlohmann::json& v = read.Raw("weights");
    const std::string allowed =
        "an array of 1 to 1000 numbers >= 0, newest first, the first > 0";
    if (!v.is_array() || v.empty() || v.size() > 1000) read.Fail("weights", v, allowed);
    weights.clear();
    for (size_t i = 0; i < v.size(); ++i) {
      const nlohmann::json& e = v[i];
      const bool ok = e.is_number() && std::isfinite(e.get<double>()) && e.get<double>() >= 0 &&
                      (i > 0 || e.get<double>() > 0);
      if (!ok) {
        read.Fail("weights/" + std::to_string(i), e,
                  i == 0 ? "a number > 0 (the newest measurement must count)" : "a number >= 0");
      }
      weights.push_back(e.get<double>());
    }
  }
  // Normalised once: the weights sum to 1 over a full window (MovingAverage renormalises while
  // the window fills).
  double total = 0;
  for (double w : weights) total += w;
  for (double& w : weights) w /= total;
  return MovingAverage::Window(std::move(weights));
}

class WmaObserver final : public MovingAverageObserver {
 public:
  /// Reads `weights`. @throws sdk::Error naming the key and the value.
  WmaObserver(const nlohmann::json& config, const sdk::Context& /*context*/)
      : MovingAverageObserver(FromEntry(config)) {}
};

}  // namespace
}  // namespace clothmpc::observers

CLOTHMPC_EXPORT_OBSERVER(clothmpc::observers::WmaObserver, "observer/wma", "0.1.0",
                         "weighted moving average of the measured node positions (weights "
                         "newest first, normalised)",
                         clothmpc::observers::kSchema)
