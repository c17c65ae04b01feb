// The single arm in TCP-pose variables (clothmpc's own formulation, beyond the paper): per
// step the corner-line centre moves by Δc (3, local frame) and its direction turns by a yaw
// Δψ and a pitch Δθ, so the two corners are c ± (L/2) e(ψ, θ) with
// e = (cos θ cos ψ, cos θ sin ψ, sin θ). The rigid link ||p_R - p_L|| = L then holds by
// construction: the problem has only box bounds and no non-convex equality. The cost is the
// paper's (eq. objfun_Du) on the corner displacements these variables command, with exact
// gradient and Hessian by the chain rule.
#ifndef CLOTHMPC_MPC_TCP_POSE_PROBLEM_H_
#define CLOTHMPC_MPC_TCP_POSE_PROBLEM_H_

#include <memory>

#include "clothmpc/mpc/problem.h"

namespace clothmpc::mpc {

class TcpPoseProblem final : public MpcProblem {
 public:
  /// options.link is ignored (the link is built in); state bounds are not supported.
  /// The box: |Δc| <= max_step_m per axis, |Δψ|, |Δθ| <= 2 max_step_m / L (a corner then moves
  /// at most about max_step_m per step through the turn).
  TcpPoseProblem(const LinearModel& com, const ProblemOptions& options);

  void Update(const Eigen::VectorXd& x0_local, const Vec6& u_prev_local,
              const std::vector<Vec6>& window_local, const Eigen::Matrix3d& R_WL) override;
  int num_vars() const override { return 5 * hp_; }
  int num_constraints() const override { return 0; }
  Eigen::VectorXd ReferenceGuess() const override;
  Eigen::VectorXd ShiftedGuess(const Eigen::VectorXd& previous_w,
                               const Eigen::Matrix3d& R_new_old) const override;
  std::vector<Vec6> Inputs(const Eigen::VectorXd& w) const override;
  clothmpc_problem View(const double* initial_guess, double time_limit_s,
                        int32_t (*should_stop)(void*), void* stop_user) override;

  double Objective(const Eigen::VectorXd& w) const;
  Eigen::VectorXd Gradient(const Eigen::VectorXd& w) const;
  Eigen::MatrixXd Hessian(const Eigen::VectorXd& w) const;

 private:
  struct Geometry;  // corner positions and direction derivatives for one w
  Geometry Evaluate(const Eigen::VectorXd& w) const;
  static int32_t ShouldStop(void* user);

  int hp_;
  double half_width_;
  CornerProblem corners_;   // the cost in corner displacements U (link off)
  Eigen::MatrixXd T_;       // U = T P - [P_0; 0; ...]
  Eigen::MatrixXd HP_;      // T' H T
  Vec6 p0_ = Vec6::Zero();  // current upper corners (local, interleaved)
  double psi0_ = 0, theta0_ = 0;
  std::vector<Vec6> window_;
  Eigen::VectorXd var_lb_, var_ub_;
  int32_t (*stop_fn_)(void*) = nullptr;
  void* stop_user_ = nullptr;
};

}  // namespace clothmpc::mpc

#endif  // CLOTHMPC_MPC_TCP_POSE_PROBLEM_H_
