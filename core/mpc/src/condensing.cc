#include "clothmpc/mpc/condensing.h"

#include <string>

#include "clothmpc/common/error.h"

namespace clothmpc::mpc {

Prediction Condense(const LinearModel& model, const Eigen::MatrixXd& S, int horizon) {
  const Eigen::Index ns = model.A.rows();
  if (horizon < 1 || model.A.cols() != ns || model.B.rows() != ns || model.B.cols() != 6 ||
      model.f.size() != ns || S.cols() != ns) {
    throw RuntimeError("Condense: inconsistent model (A " + std::to_string(model.A.rows()) + "x" +
                       std::to_string(model.A.cols()) + ", B " + std::to_string(model.B.rows()) +
                       "x" + std::to_string(model.B.cols()) + ") or horizon " +
                       std::to_string(horizon));
  }
  const int k = static_cast<int>(S.rows());
  Prediction p;
  p.horizon = horizon;
  p.rows = k;
  p.Phi.resize(k * horizon, ns);
  p.Gamma = Eigen::MatrixXd::Zero(k * horizon, 6 * horizon);
  p.c.resize(k * horizon);
  // M_m = S A^m, built by right-multiplication; MB_m = M_m B; Mf_m = M_m Ts f.
  std::vector<Eigen::MatrixXd> MB(horizon);
  std::vector<Eigen::VectorXd> Mf(horizon);
  Eigen::MatrixXd M = S;
  const Eigen::VectorXd tsf = model.ts_s * model.f;
  for (int m = 0; m < horizon; ++m) {
    MB[m] = M * model.B;
    Mf[m] = M * tsf;
    M = M * model.A;  // now S A^{m+1}
    p.Phi.middleRows(k * m, k) = M;
  }
  for (int i = 1; i <= horizon; ++i) {
    Eigen::VectorXd ci = Eigen::VectorXd::Zero(k);
    for (int j = 0; j < i; ++j) {
      p.Gamma.block(k * (i - 1), 6 * j, k, 6) = MB[i - 1 - j];
      ci += Mf[j];
    }
    p.c.segment(k * (i - 1), k) = ci;
  }
  return p;
}

}  // namespace clothmpc::mpc
