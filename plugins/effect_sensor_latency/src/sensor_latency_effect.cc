// effect/sensor_latency: what the model reports is the true state of `latency_s` ago,
// x_reported(t) = x(t − L), as a camera and segmentation pipeline that delivers its mesh late
// (the paper's vision: ~0.1 s). The states are read back by linear interpolation between the
// model's steps (whole steps exact); before t = L the initial state is reported. The force
// effects and the model itself always see the true state.
#include "clothmpc/effects/time_history.h"

namespace clothmpc::effects {
namespace {

constexpr DelayKeys kKeys{
    "latency_s", "L, the sensing latency; at most max_latency_s",
    "max_latency_s", "the longest latency a fit may set (the state history kept), not a parameter"};

// The entry's options; latency_s is the one learnable parameter.
sdk::OptionTable Options() {
  // The schema states the physical bound of max_latency_s (> 0); the plug-in keeps the
  // tighter check it always had (>= 1e-9 s, a history of at least one sample).
  return DelayOptions("effect/sensor_latency",
                      "The model reports the state of latency_s ago (linear interpolation "
                      "between steps; whole steps exact; the initial state until then). "
                      "Default: no latency.",
                      kKeys)
      .Schema({{"minimum", nullptr}, {"exclusiveMinimum", 0}});
}

class SensorLatency final : public DelayEffect<Options, CLOTHMPC_EFFECT_OUTPUT> {
 public:
  SensorLatency(const nlohmann::json& entry, const sdk::Context& /*context*/)
      : DelayEffect(entry, kKeys) {}

  void Reset(const clothmpc_cloth_view& initial) override {
    const size_t n6 = 6 * static_cast<size_t>(initial.n_rows) * initial.n_cols;
    Restart(Eigen::Map<const Eigen::VectorXd>(initial.state, static_cast<Eigen::Index>(n6)));
    size_ = n6;
  }

  void TransformOutput(const clothmpc_cloth_view& cloth, double* observed) override {
    const size_t n6 = 6 * static_cast<size_t>(cloth.n_rows) * cloth.n_cols;
    if (size_ != n6) throw sdk::Error(name() + ": transform_output before reset");
    const Eigen::Map<const Eigen::VectorXd> x(cloth.state, static_cast<Eigen::Index>(n6));
    // The output after reset (t = 0) is the initial state itself, already in the history.
    if (cloth.t_s > 0) Record(cloth.t_s, x);
    Eigen::Map<Eigen::VectorXd>(observed, static_cast<Eigen::Index>(n6)) = Late(cloth.t_s);
  }

 private:
  size_t size_ = 0;
};

}  // namespace
}  // namespace clothmpc::effects

CLOTHMPC_EXPORT_KIT_EFFECT(clothmpc::effects::SensorLatency, "0.1.0",
    "the model reports the state of latency_s ago")
