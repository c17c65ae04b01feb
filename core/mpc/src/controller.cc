#include "clothmpc/mpc/controller.h"

#include "clothmpc/mesh/mesh.h"
#include "clothmpc/mpc/tcp_pose_problem.h"

namespace clothmpc::mpc {

Controller::Controller(const LinearModel& com, const ProblemOptions& options, WarmStart warm_start,
                       Parametrisation parametrisation)
    : horizon_(options.horizon_steps), warm_start_(warm_start), num_nodes_(com.num_nodes()) {
  if (parametrisation == Parametrisation::kTcpPose) {
    problem_ = std::make_unique<TcpPoseProblem>(com, options);
  } else {
    problem_ = std::make_unique<CornerProblem>(com, options);
  }
}

clothmpc_problem Controller::Prepare(const PlanRequest& request, double time_limit_s,
                                     int32_t (*should_stop)(void*), void* stop_user) {
  // docs/method.md §1.6: A, B, f are never rotated; the state and the window are rotated into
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
  problem_->Update(x, request.u_prev_local, window, R_WL_);
  // Warm start: the previous solution shifted by one step, its local vectors expressed in the
  // new local frame; or the authors' reference increments.
  guess_ = warm_start_ == WarmStart::kShifted && have_previous_
               ? problem_->ShiftedGuess(previous_w_, R_LW * previous_R_WL_)
               : problem_->ReferenceGuess();
  return problem_->View(guess_.data(), time_limit_s, should_stop, stop_user);
}

Sequence Controller::Accept(const double* w_raw) {
  const Eigen::Map<const Eigen::VectorXd> w(w_raw, problem_->num_vars());
  Sequence s;
  s.id = solves_++;
  s.made_at_step = step_;
  s.inputs_local = problem_->Inputs(w);
  mesh::CornerPair p = command_W_;
  s.absolute_W.reserve(s.inputs_local.size());
  for (const Vec6& u : s.inputs_local) {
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
