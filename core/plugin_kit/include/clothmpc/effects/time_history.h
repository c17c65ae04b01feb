// A history of timed samples (commands, states) read back at an earlier time, and the base of
// the delay effects that keep one (actuation delay, sensor latency): linear interpolation
// between samples, the first sample before it, and exact samples when the time falls on one
// within kSnap (a delay of k T_s computed in floating point, 0.3 − 0.2 = 0.0999..., must return
// sample j − k bit for bit).
#ifndef CLOTHMPC_EFFECTS_TIME_HISTORY_H_
#define CLOTHMPC_EFFECTS_TIME_HISTORY_H_

#include <algorithm>
#include <cstdint>
#include <deque>
#include <string>
#include <utility>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "clothmpc/effects/effect_base.h"
#include "clothmpc/sdk/plugin.h"

namespace clothmpc::effects {

class TimeHistory {
 public:
  static constexpr double kSnap = 1e-9;  ///< [s]

  void Clear() { samples_.clear(); }

  /// Appends a sample; times must not decrease. @throws sdk::Error otherwise.
  void Push(double t_s, const Eigen::VectorXd& value) {
    if (!samples_.empty() && t_s < samples_.back().t_s) {
      throw sdk::Error("time went back from " + std::to_string(samples_.back().t_s) + " to " +
                       std::to_string(t_s) + " s; reset the model to start over");
    }
    samples_.push_back({t_s, value});
  }

  /// The value at t_s. @pre at least one sample.
  Eigen::VectorXd At(double t_s) const {
    if (t_s <= samples_.front().t_s + kSnap) return samples_.front().value;
    // The first sample later than t_s - kSnap.
    const auto it = std::upper_bound(samples_.begin(), samples_.end(), t_s - kSnap,
                                     [](double t, const Sample& s) { return t < s.t_s; });
    if (it == samples_.end()) return samples_.back().value;
    if (it->t_s - t_s <= kSnap) return it->value;  // on a sample (within kSnap)
    const Sample& b = *it;
    const Sample& a = *(it - 1);
    if (t_s - a.t_s <= kSnap) return a.value;
    const double w = (t_s - a.t_s) / (b.t_s - a.t_s);
    return (1.0 - w) * a.value + w * b.value;
  }

  /// Forgets samples no longer needed to read any time >= t_s (keeps one at or before it).
  void DropBefore(double t_s) {
    while (samples_.size() > 1 && samples_[1].t_s <= t_s - kSnap) samples_.pop_front();
  }

  size_t size() const { return samples_.size(); }

 private:
  struct Sample {
    double t_s;
    Eigen::VectorXd value;
  };
  std::deque<Sample> samples_;
};

/// The two options of a delay effect, by name and meaning: the delay d (its one learnable
/// parameter) and the longest delay a fit may set (the history kept, not a parameter).
struct DelayKeys {
  const char* delay;       ///< e.g. "delay_s"
  const char* delay_text;  ///< its description
  const char* max;         ///< e.g. "max_delay_s"
  const char* max_text;    ///< its description
};

/// Declares a delay effect's options: `keys.delay` in [0, 60] s (default 0: no delay), then
/// `keys.max` in [1e-9, 60] s (default 1 s; at least 1 ns: a history of at least one sample).
/// The modifiers that follow change `keys.max`, the last one declared.
inline sdk::OptionTable DelayOptions(std::string name, std::string description,
                                     const DelayKeys& keys) {
  return EffectOptions(std::move(name), std::move(description))
      .Number(keys.delay, 0.0, "s", keys.delay_text)
      .Min(0).Max(60).Param()
      .Number(keys.max, 1.0, "s", keys.max_text)
      .Min(1e-9).Max(60);
}

/// The base of the delay effects: parameter 0 is the delay d, at most the fixed setting
/// `max_key` (the history kept, so a fit cannot ask for more), and the effect's signal is read
/// back d late from a TimeHistory of that length.
template <sdk::OptionTable (*Declare)(), uint32_t Hooks>
class DelayEffect : public KitEffect<Declare, Hooks> {
 protected:
  /// @throws sdk::Error for a bad entry or a delay above the setting `keys.max`.
  DelayEffect(const nlohmann::json& entry, const DelayKeys& keys)
      : KitEffect<Declare, Hooks>(entry),
        max_key_(keys.max),
        max_delay_s_(this->Setting(max_key_)) {
    CheckParams("");
  }

  void CheckParams(const std::string& where) const override {
    this->CheckAtMost(where, 0, max_key_, max_delay_s_);
  }

  /// Starts the history over: `x0` at t = 0, what is read back until d has passed.
  void Restart(const Eigen::VectorXd& x0) {
    history_.Clear();
    history_.Push(0.0, x0);
  }
  /// Records the signal's value at t_s. @throws sdk::Error when time went back.
  void Record(double t_s, const Eigen::VectorXd& x) { history_.Push(t_s, x); }
  /// The value recorded d before t_s; forgets what no delay up to the setting reaches any more.
  Eigen::VectorXd Late(double t_s) {
    Eigen::VectorXd late = history_.At(t_s - this->param(0));
    history_.DropBefore(t_s - max_delay_s_);
    return late;
  }

 private:
  std::string max_key_;
  double max_delay_s_;
  TimeHistory history_;
};

}  // namespace clothmpc::effects

#endif  // CLOTHMPC_EFFECTS_TIME_HISTORY_H_
