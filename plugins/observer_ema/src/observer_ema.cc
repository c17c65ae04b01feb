// observer/ema: the exponential moving average of the real setup (paper Sec. IV-C,
// eq. 4_filtereq), y_f(k) = α y(k) + (1 - α) y_f(k-1) on the node positions, α = 0.66 as the
// authors chose (0.5 for their W_V = 1 runs). The authors' filter node is not published
// (method-notes §2.5, §7 item 10); this is the equation of the paper.
#include <nlohmann/json.hpp>

#include "clothmpc/observers/entry_reader.h"
#include "clothmpc/observers/moving_average.h"
#include "clothmpc/sdk/plugin.h"

namespace clothmpc::observers {
namespace {

constexpr const char* kName = "observer/ema";

constexpr const char* kSchema = R"json({
  "type": "object",
  "description": "Exponential moving average of the node positions (paper eq. 4_filtereq); velocities are the backward difference of the filtered positions over the capture times.",
  "properties": {
    "alpha": {"type": "number", "exclusiveMinimum": 0, "maximum": 1, "default": 0.66,
      "description": "α of eq. (4_filtereq), the weight of the newest measurement; 1 = no filtering"}
  }
})json";

MovingAverage FromEntry(const nlohmann::json& config) {
  const EntryReader read(kName, config, {"alpha"});
  return MovingAverage::Exponential(read.Number("alpha", 0.66, 0.0, true, 1.0, false));
}

class EmaObserver final : public MovingAverageObserver {
 public:
  /// Reads `alpha`. @throws sdk::Error naming the key and the value.
  EmaObserver(const nlohmann::json& config, const sdk::Context& /*context*/)
      : MovingAverageObserver(FromEntry(config)) {}
};

}  // namespace
}  // namespace clothmpc::observers

CLOTHMPC_EXPORT_OBSERVER(clothmpc::observers::EmaObserver, "observer/ema", "0.1.0",
                         "exponential moving average of the measured node positions (paper "
                         "eq. 4_filtereq, α = 0.66)",
                         clothmpc::observers::kSchema)
