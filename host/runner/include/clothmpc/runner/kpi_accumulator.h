// The run's counters and extremes (kpis.json): every solve, step and measurement outcome of
// the loop is added here, in one place.
#ifndef CLOTHMPC_RUNNER_KPI_ACCUMULATOR_H_
#define CLOTHMPC_RUNNER_KPI_ACCUMULATOR_H_

#include <string>

#include "clothmpc/mesh/frames.h"
#include "clothmpc/runner/run_result.h"

namespace clothmpc::runner {

/// What the loop knows of one finished solve.
struct SolveRecord {
  bool usable = false;
  bool timed_out = false;
  bool invalid_estimate = false;  ///< not solved: the estimate was not finite
  std::string error;              ///< the plug-in call's error ("" when it returned)
  double seconds = 0;
};

/// Adds up the KPIs of the paper (eq. KPI2 here; KPI1 from the log, ComputeTrackingKpis) and
/// the fault counters of a run.
class KpiAccumulator {
 public:
  /// A finished solve: counts it, its timeout or failure, and its time (eq. KPI2: the mean).
  void AddSolve(const SolveRecord& s);
  /// One control step: held (no element left, or no solve usable yet), a fallback (no new
  /// sequence for it), a command the workspace box shortened.
  void AddStep(bool held, bool fallback, bool workspace_clamped);
  /// The command moved `from` -> `to`: the largest local displacement and the link's error
  /// against its length `link_length_m`; returns that error [m].
  double AddMotion(const mesh::CornerPair& from, const mesh::CornerPair& to, double link_length_m);
  /// The observer's outcome of one measurement (CLOTHMPC_FEEDBACK_*).
  void AddFeedback(int outcome);
  /// A camera sample the vision chain could not use.
  void AddVisionUnusable() { ++kpis_.vision_unusable; }

  Kpis& kpis() { return kpis_; }
  const Kpis& kpis() const { return kpis_; }

 private:
  Kpis kpis_;
  double solve_time_sum_s_ = 0;
};

}  // namespace clothmpc::runner

#endif  // CLOTHMPC_RUNNER_KPI_ACCUMULATOR_H_
