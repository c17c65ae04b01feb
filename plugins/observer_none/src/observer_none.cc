// observer/none: no filter, no backup model; the estimate is the latest measurement as it
// arrived. This is the paper's linear simulation (simulation_cl_lin), where the COM starts
// every step from the plant's state.
#include <algorithm>
#include <cmath>
#include <vector>

#include "clothmpc/sdk/options.h"
#include "clothmpc/sdk/plugin.h"

namespace {

class NoObserver final : public clothmpc::sdk::Observer {
 public:
  NoObserver(const nlohmann::json& /*config*/, const clothmpc::sdk::Context& /*context*/) {}

  clothmpc_observer_info Info() const override {
    clothmpc_observer_info info{};
    info.role = CLOTHMPC_OBSERVER_ESTIMATOR;
    info.n_rows = 0;  // the estimate has the measurement's size
    info.n_cols = 0;
    return info;
  }

  void Reset(const double* state, int n_rows, int n_cols, double t_s) override {
    n_ = n_rows * n_cols;
    state_.assign(state, state + 6 * n_);
    last_t_ = t_s;
  }

  int Correct(const clothmpc_measurement& m, double /*t_now_s*/,
              clothmpc_measurement* /*filtered*/) override {
    if (m.n_rows * m.n_cols != n_ || m.frame != CLOTHMPC_FRAME_WORLD) {
      return CLOTHMPC_FEEDBACK_INVALID;
    }
    for (int i = 0; i < 3 * n_; ++i) {
      if (!std::isfinite(m.positions[i])) return CLOTHMPC_FEEDBACK_INVALID;
    }
    const double dt = m.capture_time_s - last_t_;
    for (int i = 0; i < 3 * n_; ++i) {
      // Without measured velocities, a backward difference (as update_som does).
      const double v = m.has_velocity ? m.velocities[i]
                                      : (dt > 0 ? (m.positions[i] - state_[i]) / dt : 0.0);
      state_[3 * n_ + i] = v;
      state_[i] = m.positions[i];
    }
    last_t_ = m.capture_time_s;
    return CLOTHMPC_FEEDBACK_ACCEPTED;
  }

  void GetEstimate(double* state, size_t length) const override {
    if (length != state_.size()) throw clothmpc::sdk::Error("get_estimate: wrong size");
    std::copy(state_.begin(), state_.end(), state);
  }

 private:
  int n_ = 0;
  std::vector<double> state_;
  double last_t_ = 0;
};

}  // namespace

CLOTHMPC_EXPORT_OBSERVER(NoObserver, "observer/none", "0.1.0",
                         "no filter and no backup model: the estimate is the latest measurement",
                         // No options; the entry is not read (any key passes, as it always has).
                         [] {
                           static const clothmpc::sdk::OptionTable table("observer/none");
                           return table.schema_text();
                         }())
