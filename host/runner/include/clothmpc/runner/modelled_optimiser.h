// The optimiser of the paper's real-time scheme (Sec. III-C; the authors' two nodes, docs/method.md
// §2.3) on the deterministic clock, with a modelled solve time: a solve taken at step k lasts
// solve_s on the robot's computer, its sequence reaches the loop at the first step at or after
// t_k + solve_s and is played from its first element (planned from the command of step k - 1),
// the optimiser is busy until then and takes the newest request when free, and a solve that
// reaches the hard limit T_s H_p / 4 is dropped (the optimiser takes the next request at once).
// With solve_s = 0 every solve is waited for: taken and played at the same step.
//
// Why: on the robot a solve takes tens of milliseconds, and a sequence that arrives d steps late
// starts from the command of d steps before, so the command moves back at every arrival and the
// loop tracks more slowly than the same controller solving at once (the real runs' commands
// trail the reference by 0.15-0.8 s; docs/recordings.md "The real node's box and solve time").
#ifndef CLOTHMPC_RUNNER_MODELLED_OPTIMISER_H_
#define CLOTHMPC_RUNNER_MODELLED_OPTIMISER_H_

#include <optional>
#include <utility>

namespace clothmpc::runner {

/// `T` is what a solve hands the loop (its outcome, or the sequence alone).
template <typename T>
class ModelledOptimiser {
 public:
  /// @param solve_s the modelled duration of every solve (>= 0); @param hard_limit_s > 0.
  ModelledOptimiser(double solve_s, double ts_s, double hard_limit_s)
      : solve_s_(solve_s), ts_s_(ts_s), hard_limit_s_(hard_limit_s) {}

  /// Whether the optimiser is free to take step k's request.
  bool Free(int k) const { return k >= free_step_; }

  /// Takes step k's request (Free(k) must hold): the optimiser is busy until the solve ends.
  /// False when the solve is dropped at the hard limit; else Hold() keeps what it gives.
  bool Take(int k) {
    if (solve_s_ >= hard_limit_s_) {
      free_step_ = FirstStepAtOrAfter(k, hard_limit_s_);
      return false;
    }
    arrives_ = free_step_ = FirstStepAtOrAfter(k, solve_s_);
    return true;
  }

  /// What the solve just taken gives the loop when it arrives.
  void Hold(T item) { in_flight_ = std::move(item); }

  /// What has arrived by step k (once), else nothing.
  std::optional<T> Arrived(int k) {
    if (!in_flight_ || arrives_ > k) return std::nullopt;
    std::optional<T> out = std::move(in_flight_);
    in_flight_.reset();
    return out;
  }

 private:
  // The first step whose time is at or after t_k + d (k itself for d = 0, else at least k + 1:
  // the loop reads a finished sequence at the start of a step).
  int FirstStepAtOrAfter(int k, double d) const {
    if (d <= 0) return k;
    int steps = static_cast<int>(d / ts_s_ - 1e-9);
    if (steps * ts_s_ < d - 1e-12) ++steps;
    return k + (steps < 1 ? 1 : steps);
  }

  double solve_s_, ts_s_, hard_limit_s_;
  int free_step_ = 0, arrives_ = 0;
  std::optional<T> in_flight_;
};

}  // namespace clothmpc::runner

#endif  // CLOTHMPC_RUNNER_MODELLED_OPTIMISER_H_
