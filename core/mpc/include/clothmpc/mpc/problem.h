// The MPC open-loop problem of eq. (optprob_onearm) as the authors coded it (docs/method.md
// §2.1): the decision variables are only the inputs w = [u_0; ...; u_{Hp-1}] (per-step
// displacements of the upper corners in the local frame, [xL, xR, yL, yR, zL, zR] each),
//   J = sum_{i=1}^{Hp} (y_i - r_i)' W_Q Q_a (y_i - r_i) + sum_{i=0}^{Hp-1} Δu_i' W_R Δu_i
// (or u_i' W_R u_i), no terminal term; box |u| <= ubound; optionally the rigid link
//   ||p_UR(i) - p_UL(i)||^2 - L^2 in [-gbound, gbound], i = 1..Hp,
// and optionally the paper's state set X (linear in w after condensing). Exact derivatives.
#ifndef CLOTHMPC_MPC_PROBLEM_H_
#define CLOTHMPC_MPC_PROBLEM_H_

#include <vector>

#include <Eigen/Core>

#include "clothmpc/mpc/condensing.h"
#include "clothmpc/sdk/abi.h"

namespace clothmpc::mpc {

using Vec6 = Eigen::Matrix<double, 6, 1>;

enum class Penalty { kDeltaU, kU };
/// Adaptive Q of eq. (adaptive_Q): off, one norm over the 6-vector (MATLAB), or one norm per
/// corner (C++ get_adaptive_Q). docs/method.md §7 item 7.
enum class AdaptiveQ { kOff, kJoint, kPerCorner };
enum class Link { kOff, kEquality };

struct StateBounds {
  bool enabled = false;
  Eigen::Vector3d position_min_W = Eigen::Vector3d::Constant(-1e9);  ///< world box [m]
  Eigen::Vector3d position_max_W = Eigen::Vector3d::Constant(1e9);
  double speed_max_m_per_s = 0.0;  ///< per local axis, every node; <= 0: none
};

struct ProblemOptions {
  int horizon_steps = 25;
  Penalty penalty = Penalty::kDeltaU;
  AdaptiveQ adaptive_q = AdaptiveQ::kOff;
  Vec6 q = Vec6::Ones();         ///< W_Q Q per output coordinate
  Vec6 r = Vec6::Constant(0.2);  ///< W_R R per input coordinate
  double max_step_m = 0.05;      ///< ubound
  Link link = Link::kEquality;
  double link_tolerance_m2 = 0.0;  ///< gbound
  double link_length_m = 0.3;      ///< L, the cloth width (docs/method.md §1.1)
  StateBounds state_bounds;
};

/// What the controller needs of an open-loop problem, whatever its decision variables.
class MpcProblem {
 public:
  virtual ~MpcProblem() = default;
  /// Per-step data, all in the local frame (see CornerProblem::Update).
  virtual void Update(const Eigen::VectorXd& x0_local, const Vec6& u_prev_local,
                      const std::vector<Vec6>& window_local, const Eigen::Matrix3d& R_WL) = 0;
  virtual int num_vars() const = 0;
  virtual int num_constraints() const = 0;
  /// The authors' initial guess (reference increments), in this problem's variables.
  virtual Eigen::VectorXd ReferenceGuess() const = 0;
  /// The previous solution shifted by one step; R_new_old rotates the old local frame into
  /// the new one.
  virtual Eigen::VectorXd ShiftedGuess(const Eigen::VectorXd& previous_w,
                                       const Eigen::Matrix3d& R_new_old) const = 0;
  /// The per-step corner displacements (local frame) that variables w command.
  virtual std::vector<Vec6> Inputs(const Eigen::VectorXd& w) const = 0;
  /// A C view for a solver plug-in. `initial_guess` must outlive the solve.
  virtual clothmpc_problem View(const double* initial_guess, double time_limit_s,
                                int32_t (*should_stop)(void*), void* stop_user) = 0;
};

/// The condensed problem for one step. Owns every buffer the C callbacks read.
class CornerProblem final : public MpcProblem {
 public:
  /// Builds the horizon-invariant parts (prediction matrices, Hessian pieces) once.
  CornerProblem(const LinearModel& com, const ProblemOptions& options);

  /// Sets the per-step data (all in the local frame): the COM state x_0 (6N), the previous
  /// applied input u_{-1}, the reference window r_0..r_Hp (Hp+1 rows), and, for state bounds,
  /// R_WL (local -> world rotation) and the world position of the local origin (zero: the
  /// model rotates absolute positions).
  void Update(const Eigen::VectorXd& x0_local, const Vec6& u_prev_local,
              const std::vector<Vec6>& window_local, const Eigen::Matrix3d& R_WL) override;

  int num_vars() const override { return 6 * options_.horizon_steps; }
  int num_constraints() const override { return num_link_ + num_state_rows_; }
  const ProblemOptions& options() const { return options_; }

  /// The authors' initial guess: reference increments [r_1 - r_0, ..., r_Hp - r_{Hp-1}]
  /// (the C++ variant; MATLAB ends with a zero), so the guess starts on the reference.
  Eigen::VectorXd ReferenceGuess() const override;
  Eigen::VectorXd ShiftedGuess(const Eigen::VectorXd& previous_w,
                               const Eigen::Matrix3d& R_new_old) const override;
  std::vector<Vec6> Inputs(const Eigen::VectorXd& w) const override;

  clothmpc_problem View(const double* initial_guess, double time_limit_s,
                        int32_t (*should_stop)(void*), void* stop_user) override;

  /// Lower corners y_0 of the last x_0 (local frame).
  Vec6 InitialOutputs() const { return y0_; }
  /// Upper corners of the last x_0, interleaved (local frame).
  Vec6 InitialInputs() const { return p_upper0_; }

  // Evaluation (also used by tests and by the fast solver's reference checks).
  double Objective(const Eigen::VectorXd& w) const;
  Eigen::VectorXd Gradient(const Eigen::VectorXd& w) const;
  Eigen::VectorXd Constraints(const Eigen::VectorXd& w) const;
  Eigen::MatrixXd Jacobian(const Eigen::VectorXd& w) const;  ///< m x n
  Eigen::MatrixXd LagrangianHessian(const Eigen::VectorXd& w, double obj_factor,
                                    const Eigen::VectorXd& lambda) const;
  // The same into the caller's buffers (the C callbacks: no allocation per evaluation).
  // ObjectiveAt keeps H w, which GradientInto at the bit-identical point reuses (one thread at
  // a time, as the ABI's callbacks are called).
  double ObjectiveAt(const double* w) const;
  void GradientInto(const double* w, double* grad) const;
  void ConstraintsInto(const double* w, double* g) const;
  void JacobianInto(const double* w, double* jac_row_major) const;  ///< m x n, row-major
  void LagrangianHessianInto(const double* w, double obj_factor, const double* lambda,
                             double* hess) const;  ///< n x n, column-major
  /// Predicted outputs Y = [y_1; ...; y_Hp] (local frame) for inputs w.
  Eigen::VectorXd PredictOutputs(const Eigen::VectorXd& w) const;
  /// max over i of | ||p_UR(i) - p_UL(i)|| - L | for inputs w.
  double MaxLinkError(const Eigen::VectorXd& w) const;
  /// max constraint violation (box and general constraints) for inputs w.
  double MaxViolation(const Eigen::VectorXd& w) const;

  const Eigen::MatrixXd& hessian() const { return H_; }
  const Eigen::VectorXd& linear_term() const { return g_; }

 private:
  void BuildHessian(const Vec6& q_effective);
  static int32_t ShouldStop(void* user);

  ProblemOptions options_;
  int n_ = 0;
  int num_link_ = 0;
  int num_state_rows_ = 0;
  Prediction out_;    // outputs
  Prediction state_;  // positions and velocities (only with state bounds)
  std::vector<Eigen::MatrixXd> G_;  // Σ_i (row c of Γ_i)'(row c of Γ_i), c = 0..5
  Eigen::MatrixXd DRD_;             // D' 𝓡 D
  Eigen::MatrixXd H_;               // 2 (Γ'𝒬Γ + D'𝓡D)
  Eigen::VectorXd g_;               // linear term
  // H w at the last point ObjectiveAt saw (w_of_hw_): a solver evaluates f and ∇f at the same
  // accepted point, and the product is the same bits either way (docs/results.md "Speed of the
  // MPC solve"). Cleared whenever H changes.
  mutable Eigen::VectorXd hw_, w_of_hw_;
  mutable bool hw_valid_ = false;
  // H per axis when every entry coupling two axes is exactly zero (checked whenever H is
  // built): H(vars, vars) of each axis, column-major, for HessianTimes.
  bool h_per_axis_ = false;
  std::vector<std::vector<int>> axis_vars_;
  std::vector<Eigen::MatrixXd> axis_blocks_;
  mutable Eigen::VectorXd axis_sum_, axis_total_;
  mutable std::vector<double> lambda_tail_;  // LagrangianHessianInto's Λ(m)
  void SplitHessianPerAxis();
  void HessianTimes(const double* w, Eigen::VectorXd& out) const;
  double c0_ = 0.0;                 // constant term
  Eigen::Vector3d d0_ = Eigen::Vector3d::Zero();  // p_UR - p_UL of x_0
  Eigen::MatrixXd state_G_;         // state-bound rows: G w + h within [lo, hi]
  Eigen::VectorXd state_h_, state_lo_, state_hi_;
  std::vector<Vec6> window_;
  int upper_left_ = 0, upper_right_ = 0, num_nodes_ = 0;
  Eigen::VectorXd free_outputs_;    // Φ x0 + c
  Vec6 y0_ = Vec6::Zero(), p_upper0_ = Vec6::Zero();
  int32_t (*stop_fn_)(void*) = nullptr;
  void* stop_user_ = nullptr;
  // Buffers the C view points at.
  Eigen::VectorXd var_lb_, var_ub_, con_lb_, con_ub_;
  std::vector<int32_t> var_group_;
};

}  // namespace clothmpc::mpc

#endif  // CLOTHMPC_MPC_PROBLEM_H_
