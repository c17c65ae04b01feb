// observer/sma: the simple moving average, one of the filters the authors compared in the real
// setup (paper Sec. IV-C): the plain mean of the node positions of the last w measurements.
#include <vector>

#include "clothmpc/observers/moving_average.h"

namespace clothmpc::observers {
namespace {

sdk::OptionTable Options() {
  return MovingAverageOptions("observer/sma",
                              "Simple moving average of the node positions over the last "
                              "window_samples measurements (fewer at the start)")
      .Integer("window_samples", 3,
               "w: how many of the latest measurements are averaged; 1 = no filtering")
      .Range(1, 1000);
}

MovingAverage FromEntry(const sdk::Entry& read) {
  const int w = read.Integer("window_samples");
  return MovingAverage::Window(std::vector<double>(static_cast<size_t>(w), 1.0));
}

}  // namespace
}  // namespace clothmpc::observers

CLOTHMPC_EXPORT_MOVING_AVERAGE(clothmpc::observers::Options, clothmpc::observers::FromEntry,
    "0.1.0",
    "simple moving average of the measured node positions over the last "
    "w measurements")
