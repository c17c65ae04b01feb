// When the closed loop's steps happen and where the optimiser runs: inline on the
// deterministic clock, or on its own thread against the wall clock (the paper's real-time
// scheme, Sec. III-C). The loop's steps themselves are the loop's (ControlSteps).
#ifndef CLOTHMPC_RUNNER_SCHEDULER_H_
#define CLOTHMPC_RUNNER_SCHEDULER_H_

#include <atomic>
#include <chrono>
#include <string>

#include "clothmpc/mpc/controller.h"
#include "clothmpc/runner/run_result.h"

namespace clothmpc::runner {

using Clock = std::chrono::steady_clock;

/// What one solve produced.
struct SolveOutcome {
  bool usable = false;
  bool timed_out = false;
  int status = CLOTHMPC_SOLVE_FAILED;
  int iterations = 0;
  double seconds = 0;
  std::string error;              ///< the solver plug-in's error message (the call failed)
  bool invalid_estimate = false;  ///< not solved: the state estimate was not finite
  mpc::Sequence sequence;
};

/// How a solve is told to stop: the loop's abort, or its deadline (the hard limit).
struct StopContext {
  const std::atomic<bool>* abort = nullptr;
  Clock::time_point deadline = Clock::time_point::max();
};

/// The loop's parts the scheduler calls, in the order of one control step.
class ControlSteps {
 public:
  virtual ~ControlSteps() = default;
  /// Asked before step k: true ends the run there (the loop has commanded the robot to hold).
  virtual bool Interrupted(int k) = 0;
  /// The plan request of step k (reference window, estimate, last command).
  virtual mpc::PlanRequest Request(int k) = 0;
  /// Solves `request` within `limit_s` (0: none); on the optimiser thread on the wall clock.
  virtual SolveOutcome Solve(const mpc::PlanRequest& request, double limit_s, StopContext* stop) = 0;
  /// A solve has finished (the loop thread).
  virtual void Finished(const SolveOutcome& s) = 0;
  /// Step k: `fresh` is a new sequence to play from now on (null: the last one plays on),
  /// started at the element of step k when `time_align`; `finished` the solve that finished
  /// during the step (may be null).
  virtual void Step(int k, mpc::Sequence* fresh, bool time_align, const SolveOutcome* finished) = 0;
};

/// Runs the steps of a run on its clock.
class Scheduler {
 public:
  /// @param wall the wall clock (else deterministic); `time_align` and `hard_limit_s` apply to it.
  /// `solve_time_s` (deterministic clock only): the modelled solve time (ModelledOptimiser); 0 =
  /// every solve is waited for.
  Scheduler(int num_steps, double ts_s, bool wall, bool time_align, double hard_limit_s, double solve_time_s = 0)
      : num_steps_(num_steps), ts_s_(ts_s), wall_(wall), time_align_(time_align), hard_limit_s_(hard_limit_s),
        solve_time_s_(solve_time_s) {}

  /// Runs every step (or until interrupted); sets kpis.steps, steps_planned and, when a solve
  /// never returned, solver_abandoned (the thread is left running: `steps` must outlive it).
  void Run(ControlSteps& steps, Kpis& kpis);

 private:
  void RunDeterministic(ControlSteps& steps, Kpis& kpis);
  void RunModelled(ControlSteps& steps, Kpis& kpis);
  void RunWall(ControlSteps& steps, Kpis& kpis);

  int num_steps_;
  double ts_s_;
  bool wall_, time_align_;
  double hard_limit_s_;
  double solve_time_s_;
};

}  // namespace clothmpc::runner

#endif  // CLOTHMPC_RUNNER_SCHEDULER_H_
