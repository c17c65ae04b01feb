#include "clothmpc/mpc/controller.h"

#include "clothmpc/mesh/mesh.h"

namespace clothmpc::mpc {

Controller::Controller(const LinearModel& com, const ProblemOptions& options, WarmStart warm_start)
    : problem_(com, options), warm_start_(warm_start), num_nodes_(com.num_nodes()) {}

clothmpc_problem Controller::Prepare(const PlanRequest& request, double time_limit_s,
                                     int32_t (*should_stop)(void*), void* stop_user) {
  // method-notes §1.6: A, B, f are never rotated; the state and the window are rotated into
  // the local frame of the current command instead (absolute positions: the model is
  // translation invariant).
  R_WL_ = mesh::LocalFrame(request.command_W);
  command_W_ = request.command_W;
  step_ = request.step;
  const Eigen::Matrix3d R_LW = R_WL_.transpose();
  Eigen::VectorXd x = request.x_com_W;
  mesh::RotateState(x, num_nodes_, R_LW);
  std::vector<Vec6> window;
  window.reserve(request.window_W.size());
  for (const Vec6& r : request.window_W) window.push_back(mesh::RotateCorners(r, R_LW));
  problem_.Update(x, request.u_prev_local, window, R_WL_);

  const int hp = horizon();
  if (warm_start_ == WarmStart::kShifted && have_previous_) {
    // Shift by one step and express the old local inputs in the new local frame.
    const Eigen::Matrix3d R = R_LW * previous_R_WL_;
    guess_.resize(6 * hp);
    for (int j = 0; j < hp; ++j) {
      const int from = std::min(j + 1, hp - 1);
      guess_.segment<6>(6 * j) = mesh::RotateCorners(previous_w_.segment<6>(6 * from), R);
    }
    const double ub = problem_.options().max_step_m;
    guess_ = guess_.cwiseMax(-ub).cwiseMin(ub);
  } else {
    guess_ = problem_.ReferenceGuess();
  }
  return problem_.View(guess_.data(), time_limit_s, should_stop, stop_user);
}

Sequence Controller::Accept(const double* w_raw) {
  const int hp = horizon();
  const Eigen::Map<const Eigen::VectorXd> w(w_raw, 6 * hp);
  Sequence s;
  s.id = solves_++;
  s.made_at_step = step_;
  mesh::CornerPair p = command_W_;
  for (int j = 0; j < hp; ++j) {
    const Vec6 u = w.segment<6>(6 * j);
    s.inputs_local.push_back(u);
    const mesh::CornerPair d = mesh::Deinterleave(u);
    p.left_W += R_WL_ * d.left_W;
    p.right_W += R_WL_ * d.right_W;
    s.absolute_W.push_back(p);
  }
  previous_w_ = w;
  previous_R_WL_ = R_WL_;
  have_previous_ = true;
  return s;
}

}  // namespace clothmpc::mpc
