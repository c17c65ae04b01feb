// Condensing the linear COM over the horizon (docs/method.md §2.1 "Condensed form"):
// with x_{i+1} = A x_i + B u_i + Ts f and y_i = C x_i,
//   Y = [y_1; ...; y_Hp] = Phi x_0 + Gamma U + c,
//   Phi_i = C A^i,  Gamma_{i,j} = C A^{i-1-j} B (j < i),  c_i = C sum_{j<i} A^j Ts f.
// Built once per model and horizon and reused every step.
#ifndef CLOTHMPC_MPC_CONDENSING_H_
#define CLOTHMPC_MPC_CONDENSING_H_

#include <Eigen/Core>

namespace clothmpc::mpc {

/// A linear COM in its local cloth frame: x+ = A x + B u + ts f, y = C x.
struct LinearModel {
  Eigen::MatrixXd A;  ///< 6N x 6N
  Eigen::MatrixXd B;  ///< 6N x 6
  Eigen::MatrixXd C;  ///< 6 x 6N (rows select [xL, xR, yL, yR, zL, zR] of the lower corners)
  Eigen::VectorXd f;  ///< 6N, multiplied by ts (the `Ts·f` convention, docs/method.md §1.4)
  double ts_s = 0.0;
  int n_rows = 0;
  int n_cols = 0;
  int num_nodes() const { return n_rows * n_cols; }
};

/// Prediction matrices for rows `S` of the state (or the output when S = C).
struct Prediction {
  int horizon = 0;
  int rows = 0;            ///< rows per step (6 for the output)
  Eigen::MatrixXd Phi;     ///< (rows Hp) x 6N
  Eigen::MatrixXd Gamma;   ///< (rows Hp) x 6Hp, block lower-triangular
  Eigen::VectorXd c;       ///< rows Hp
};

/// Condenses rows `S` (k x 6N) of the state: z_i = S x_i for i = 1..Hp.
/// @pre horizon >= 1, model consistent (checked: throws RuntimeError).
Prediction Condense(const LinearModel& model, const Eigen::MatrixXd& S, int horizon);

}  // namespace clothmpc::mpc

#endif  // CLOTHMPC_MPC_CONDENSING_H_
