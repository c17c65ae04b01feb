// The online moving-average filters the authors compared on the vision mesh (paper Sec. IV-C,
// "Real Setup"): simple (SMA), weighted (WMA) and exponential (EMA, eq. 4_filtereq), on the
// node positions of each measurement; velocities are the backward difference of the filtered
// positions over the capture times, as update_som computes them (docs/method.md §2.5). One
// engine and one observer class serve the three plug-ins observer/sma, observer/wma and
// observer/ema; each plug-in only reads its keys and names itself.
#ifndef CLOTHMPC_OBSERVERS_MOVING_AVERAGE_H_
#define CLOTHMPC_OBSERVERS_MOVING_AVERAGE_H_

#include <algorithm>
#include <deque>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "clothmpc/observers/measurement.h"
#include "clothmpc/sdk/options.h"
#include "clothmpc/sdk/plugin.h"

namespace clothmpc::observers {

/// A causal filter over a stream of position vectors (3N each) stamped with capture times.
/// Not thread-safe.
class MovingAverage {
 public:
  /// eq. (4_filtereq): y_f(k) = α y(k) + (1 - α) y_f(k-1); the first sample initialises.
  /// @pre 0 < alpha <= 1.
  static MovingAverage Exponential(double alpha) {
    MovingAverage f;
    f.exponential_ = true;
    f.alpha_ = alpha;
    return f;
  }

  /// y_f(k) = Σ_i w_i y(k-i) / Σ_i w_i over the last weights.size() samples, `weights` newest
  /// first. While fewer samples exist, the sum runs over those present and is normalised by
  /// their weights. SMA: all weights equal. @pre weights non-empty, each >= 0, w_0 > 0.
  static MovingAverage Window(std::vector<double> weights) {
    MovingAverage f;
    f.exponential_ = false;
    f.weights_ = std::move(weights);
    return f;
  }

  /// Forgets every sample.
  void Clear() {
    history_.clear();
    count_ = 0;
  }

  /// Returns the number of samples seen since the last Clear().
  int count() const { return count_; }

  /// Adds the positions `y` (3N) captured at `t_s` and updates positions() and velocities().
  /// A sample of another size than the previous ones restarts the filter. A capture time not
  /// after the previous one keeps the previous velocity (no division by a zero interval).
  void Push(const Eigen::VectorXd& y, double t_s) {
    if (count_ > 0 && y.size() != filtered_.size()) Clear();
    const Eigen::VectorXd previous = filtered_;
    if (exponential_) {
      filtered_ = count_ == 0 ? y : Eigen::VectorXd(alpha_ * y + (1.0 - alpha_) * filtered_);
    } else {
      history_.push_front(y);
      if (history_.size() > weights_.size()) history_.pop_back();
      Eigen::VectorXd sum = Eigen::VectorXd::Zero(y.size());
      double total = 0;
      for (size_t i = 0; i < history_.size(); ++i) {
        sum += weights_[i] * history_[i];
        total += weights_[i];
      }
      filtered_ = sum / total;
    }
    if (count_ == 0) {
      velocity_ = Eigen::VectorXd::Zero(y.size());
    } else if (t_s > last_t_s_) {
      velocity_ = (filtered_ - previous) / (t_s - last_t_s_);
    }
    last_t_s_ = t_s;
    ++count_;
  }

  /// The filtered positions (3N) after the last Push(). @pre count() > 0.
  const Eigen::VectorXd& positions() const { return filtered_; }
  /// Their backward-difference velocities (3N); zero after the first sample.
  const Eigen::VectorXd& velocities() const { return velocity_; }

 private:
  MovingAverage() = default;
  bool exponential_ = true;
  double alpha_ = 1.0;
  std::vector<double> weights_;
  std::deque<Eigen::VectorXd> history_;  // raw samples, newest first
  Eigen::VectorXd filtered_, velocity_;
  double last_t_s_ = 0;
  int count_ = 0;
};

/// The filter observers (role FILTER): correct() filters the measurement into the host's
/// `filtered` buffers (same times, size and frame; velocities recomputed) and returns PASSED;
/// a measurement with a non-finite entry is INVALID and leaves the filter unchanged. The
/// estimate is the last filtered state [positions; velocities], or the reset state before any
/// measurement. Filters work in any frame: the authors filtered in the camera frame.
class MovingAverageObserver : public sdk::Observer {
 public:
  explicit MovingAverageObserver(MovingAverage filter) : filter_(std::move(filter)) {}

  clothmpc_observer_info Info() const override {
    clothmpc_observer_info info{};
    info.role = CLOTHMPC_OBSERVER_FILTER;
    info.n_rows = 0;  // the estimate has the measurement's size
    info.n_cols = 0;
    return info;
  }

  void Reset(const double* state, int n_rows, int n_cols, double /*t_s*/) override {
    const Eigen::Index n = static_cast<Eigen::Index>(n_rows) * n_cols;
    estimate_ = Eigen::Map<const Eigen::VectorXd>(state, 6 * n);
    filter_.Clear();
  }

  int Correct(const clothmpc_measurement& m, double /*t_now_s*/,
              clothmpc_measurement* filtered) override {
    if (!IsUsable(m, 1, nullptr)) return CLOTHMPC_FEEDBACK_INVALID;
    const Eigen::Index n3 = 3 * static_cast<Eigen::Index>(NumNodes(m));
    filter_.Push(Eigen::Map<const Eigen::VectorXd>(m.positions, n3), m.capture_time_s);
    estimate_.resize(2 * n3);
    estimate_ << filter_.positions(), filter_.velocities();
    if (filtered != nullptr) {
      WriteMeasurement(m, filter_.positions(), filter_.velocities(), filtered);
    }
    return CLOTHMPC_FEEDBACK_PASSED;
  }

  void GetEstimate(double* state, size_t length) const override {
    if (length != static_cast<size_t>(estimate_.size())) {
      throw sdk::Error("get_estimate: buffer of " + std::to_string(length) +
                       " doubles, the estimate has " + std::to_string(estimate_.size()) +
                       " (6 x nodes of the last measurement, or of the reset state)");
    }
    std::copy(estimate_.data(), estimate_.data() + estimate_.size(), state);
  }

 private:
  MovingAverage filter_;
  Eigen::VectorXd estimate_;
};

/// The option table of the filter plug-in `name`, `filter` saying what it averages: the
/// schema's description adds how the velocities follow, the same for every filter.
inline sdk::OptionTable MovingAverageOptions(std::string name, const std::string& filter) {
  return sdk::OptionTable(std::move(name),
                          filter + "; velocities are the backward difference of the filtered "
                                   "positions over the capture times.");
}

/// The observer of a filter plug-in: its entry is read against the table `Declare` declares
/// (an unknown key refused), and `Read` turns it into the filter (each plug-in only reads its
/// keys; the entry's accessors throw sdk::Error naming the key and the value).
template <sdk::OptionTable (*Declare)(), MovingAverage (*Read)(const sdk::Entry&)>
class MovingAverageFilter final : public MovingAverageObserver {
 public:
  MovingAverageFilter(const nlohmann::json& config, const sdk::Context& /*context*/)
      : MovingAverageObserver(Read(sdk::Entry(sdk::TableOf<Declare>(), config))) {}
};

}  // namespace clothmpc::observers

/// Exports the filter plug-in whose options `DECLARE` declares (MovingAverageOptions) and whose
/// entry, read against them, `READ` turns into its filter: the plug-in's name and schema come
/// from sdk::TableOf<DECLARE>().
#define CLOTHMPC_EXPORT_MOVING_AVERAGE(DECLARE, READ, VERSION, SUMMARY)                          \
  namespace clothmpc::observers {                                                                \
  using ExportedMovingAverage = MovingAverageFilter<DECLARE, READ>;                              \
  }                                                                                              \
  CLOTHMPC_EXPORT_OBSERVER(::clothmpc::observers::ExportedMovingAverage,                         \
                           ::clothmpc::sdk::TableOf<DECLARE>().plugin_name().c_str(), VERSION,   \
                           SUMMARY, ::clothmpc::sdk::TableOf<DECLARE>().schema_text())

#endif  // CLOTHMPC_OBSERVERS_MOVING_AVERAGE_H_
