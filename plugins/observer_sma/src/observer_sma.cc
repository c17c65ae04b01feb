// observer/sma: the simple moving average, one of the filters the authors compared in the real
// setup (paper Sec. IV-C): the plain mean of the node positions of the last w measurements.
#include <vector>

#include <nlohmann/json.hpp>

#include "clothmpc/observers/moving_average.h"
#include "clothmpc/sdk/options.h"
#include "clothmpc/sdk/plugin.h"

namespace clothmpc::observers {
namespace {

constexpr const char* kName = "observer/sma";

const sdk::OptionTable& Table() {
  static const sdk::OptionTable table =
      sdk::OptionTable(kName,
                       "Simple moving average of the node positions over the last "
                       "window_samples measurements (fewer at the start); velocities are the "
                       "backward difference of the filtered positions over the capture times.")
          .Integer("window_samples", 3,
                   "w: how many of the latest measurements are averaged; 1 = no filtering")
          .Range(1, 1000);
  return table;
}

MovingAverage FromEntry(const nlohmann::json& config) {
  const int w = sdk::Entry(Table(), config).Integer("window_samples");
  return MovingAverage::Window(std::vector<double>(static_cast<size_t>(w), 1.0));
}

class SmaObserver final : public MovingAverageObserver {
 public:
  /// Reads `window_samples`. @throws sdk::Error naming the key and the value.
  SmaObserver(const nlohmann::json& config, const sdk::Context& /*context*/)
      : MovingAverageObserver(FromEntry(config)) {}
};

}  // namespace
}  // namespace clothmpc::observers

CLOTHMPC_EXPORT_OBSERVER(clothmpc::observers::SmaObserver, "observer/sma", "0.1.0",
                         "simple moving average of the measured node positions over the last "
                         "w measurements",
                         clothmpc::observers::Table().schema_text())
