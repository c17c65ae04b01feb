#include "clothmpc/runner/kpi_accumulator.h"

#include <algorithm>
#include <cmath>

namespace clothmpc::runner {

void KpiAccumulator::AddSolve(const SolveRecord& s) {
  ++kpis_.solves;
  if (s.timed_out) ++kpis_.timeouts;
  if (!s.usable && !s.timed_out) ++kpis_.solver_failures;
  if (!s.error.empty() && kpis_.solver_errors++ == 0) kpis_.first_solver_error = s.error;
  if (s.invalid_estimate) ++kpis_.invalid_estimates;
  solve_time_sum_s_ += s.seconds;
  kpis_.kpi2_max_s = std::max(kpis_.kpi2_max_s, s.seconds);
  kpis_.kpi2_s = solve_time_sum_s_ / kpis_.solves;
}

void KpiAccumulator::AddStep(bool held, bool fallback, bool workspace_clamped) {
  if (held) ++kpis_.held_steps;
  if (workspace_clamped) ++kpis_.workspace_clamped_steps;
  if (fallback) ++kpis_.fallback_steps;
}

double KpiAccumulator::AddMotion(const mesh::CornerPair& from, const mesh::CornerPair& to, double link_length_m) {
  const double link_error_m = std::abs((to.right_W - to.left_W).norm() - link_length_m);
  kpis_.max_link_error_m = std::max(kpis_.max_link_error_m, link_error_m);
  const Eigen::Matrix3d R_WL = mesh::LocalFrame(from);
  kpis_.max_step_m = std::max(kpis_.max_step_m, (R_WL.transpose() * (to.left_W - from.left_W)).cwiseAbs().maxCoeff());
  kpis_.max_step_m = std::max(kpis_.max_step_m, (R_WL.transpose() * (to.right_W - from.right_W)).cwiseAbs().maxCoeff());
  return link_error_m;
}

void KpiAccumulator::AddFeedback(int outcome) {
  switch (outcome) {
    case CLOTHMPC_FEEDBACK_ACCEPTED: ++kpis_.feedback_accepted; break;
    case CLOTHMPC_FEEDBACK_LATE: ++kpis_.feedback_late; break;
    case CLOTHMPC_FEEDBACK_FAR: ++kpis_.feedback_far; break;
    case CLOTHMPC_FEEDBACK_PASSED: ++kpis_.feedback_passed; break;
    default: ++kpis_.feedback_invalid; break;
  }
}

void ComputeTrackingKpis(const Vec6& initial_error, const std::vector<StepLog>& log, Kpis& kpis) {
  Vec6 sq = initial_error.cwiseAbs2();
  for (const StepLog& r : log) sq += (r.output - r.reference).cwiseAbs2();
  const Vec6 e = (sq / static_cast<double>(log.size() + 1)).cwiseSqrt();
  for (int i = 0; i < 6; ++i) kpis.rmse_m[i] = e[i];
  // eq. (KPI1): e = RMSE(y - r), split per corner (interleaved: L = 0, 2, 4; R = 1, 3, 5).
  const double eL = Eigen::Vector3d(e[0], e[2], e[4]).norm();
  const double eR = Eigen::Vector3d(e[1], e[3], e[5]).norm();
  kpis.kpi1_m = 0.5 * (eL + eR);
}

}  // namespace clothmpc::runner
