// observer/ema: the exponential moving average of the real setup (paper Sec. IV-C,
// eq. 4_filtereq), y_f(k) = α y(k) + (1 - α) y_f(k-1) on the node positions, α = 0.66 as the
// authors chose (0.5 for their W_V = 1 runs). The authors' filter node is not published
// (docs/method.md §2.5, §7 item 9); this is the equation of the paper.
#include "clothmpc/observers/moving_average.h"

namespace clothmpc::observers {
namespace {

sdk::OptionTable Options() {
  return MovingAverageOptions("observer/ema",
                              "Exponential moving average of the node positions (paper eq. "
                              "4_filtereq)")
      .Number("alpha", 0.66, "",
              "α of eq. (4_filtereq), the weight of the newest measurement; 1 = no "
              "filtering")
      .Above(0).Max(1);
}

MovingAverage FromEntry(const sdk::Entry& read) {
  return MovingAverage::Exponential(read.Number("alpha"));
}

}  // namespace
}  // namespace clothmpc::observers

CLOTHMPC_EXPORT_MOVING_AVERAGE(clothmpc::observers::Options, clothmpc::observers::FromEntry,
    "0.1.0",
    "exponential moving average of the measured node positions (paper "
    "eq. 4_filtereq, α = 0.66)")
