#include "clothmpc/mpc/problem.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "clothmpc/common/error.h"

namespace clothmpc::mpc {

namespace {

// Variable index of step j, coordinate c (c = 2 * axis + corner, corner 0 = L, 1 = R).
inline int Var(int j, int c) { return 6 * j + c; }
// The Cartesian axis (0 x, 1 y, 2 z) of variable v: the groups of var_group.
inline int AxisOf(int v) { return (v % 6) / 2; }

}  // namespace

CornerProblem::CornerProblem(const LinearModel& com, const ProblemOptions& options)
    : options_(options) {
  const int hp = options_.horizon_steps;
  if (hp < 1) throw InputError("horizon_steps = " + std::to_string(hp) + "; expected >= 1");
  n_ = 6 * hp;
  num_nodes_ = com.num_nodes();
  upper_left_ = num_nodes_ - com.n_cols;
  upper_right_ = num_nodes_ - 1;
  out_ = Condense(com, com.C, hp);

  // Γ'𝒬Γ = Σ_c q_c G_c with 𝒬 = blkdiag(diag(q)) repeated over the horizon, so an adaptive
  // Q_a (eq. adaptive_Q) rebuilds H with six axpys instead of a triple product.
  G_.assign(6, Eigen::MatrixXd::Zero(n_, n_));
  for (int c = 0; c < 6; ++c) {
    Eigen::MatrixXd rows(hp, n_);
    for (int i = 0; i < hp; ++i) rows.row(i) = out_.Gamma.row(6 * i + c);
    G_[c].noalias() = rows.transpose() * rows;
  }
  // D'𝓡D: slew rate Δu_i = u_i - u_{i-1} (eq. objfun_Du), or plain u.
  Eigen::VectorXd rdiag(n_);
  for (int j = 0; j < hp; ++j) rdiag.segment<6>(6 * j) = options_.r;
  if (options_.penalty == Penalty::kDeltaU) {
    Eigen::MatrixXd D = Eigen::MatrixXd::Identity(n_, n_);
    for (int j = 1; j < hp; ++j) D.block<6, 6>(6 * j, 6 * (j - 1)) = -Eigen::Matrix<double, 6, 6>::Identity();
    DRD_ = D.transpose() * rdiag.asDiagonal() * D;
  } else {
    DRD_ = rdiag.asDiagonal();
  }
  if (options_.adaptive_q == AdaptiveQ::kOff) BuildHessian(options_.q);

  num_link_ = options_.link == Link::kEquality ? hp : 0;
  if (options_.state_bounds.enabled) {
    state_ = Condense(com, Eigen::MatrixXd::Identity(6 * num_nodes_, 6 * num_nodes_), hp);
    const bool speed = options_.state_bounds.speed_max_m_per_s > 0;
    num_state_rows_ = hp * num_nodes_ * (speed ? 6 : 3);
  }

  var_lb_ = Eigen::VectorXd::Constant(n_, -options_.max_step_m);
  var_ub_ = Eigen::VectorXd::Constant(n_, options_.max_step_m);
  var_group_.resize(n_);
  for (int v = 0; v < n_; ++v) var_group_[v] = AxisOf(v);  // axis x, y, z
  con_lb_.resize(num_constraints());
  con_ub_.resize(num_constraints());
  for (int i = 0; i < num_link_; ++i) {
    con_lb_[i] = -options_.link_tolerance_m2;
    con_ub_[i] = options_.link_tolerance_m2;
  }
}

void CornerProblem::BuildHessian(const Vec6& q) {
  hw_valid_ = false;
  H_ = DRD_;
  for (int c = 0; c < 6; ++c) H_ += q[c] * G_[c];
  H_ *= 2.0;
  SplitHessianPerAxis();
}

void CornerProblem::SplitHessianPerAxis() {
  const int hp = options_.horizon_steps;
  axis_vars_.assign(3, std::vector<int>());
  for (int v = 0; v < n_; ++v) axis_vars_[static_cast<size_t>(AxisOf(v))].push_back(v);
  h_per_axis_ = true;
  for (int c = 0; c < n_ && h_per_axis_; ++c) {
    for (int r = 0; r < n_; ++r) {
      if (AxisOf(r) != AxisOf(c) && H_(r, c) != 0.0) {
        h_per_axis_ = false;
        break;
      }
    }
  }
  axis_blocks_.assign(3, Eigen::MatrixXd());
  if (!h_per_axis_) return;
  for (int a = 0; a < 3; ++a) {
    const std::vector<int>& vars = axis_vars_[static_cast<size_t>(a)];
    Eigen::MatrixXd& block = axis_blocks_[static_cast<size_t>(a)];
    block.resize(2 * hp, 2 * hp);
    for (int k = 0; k < 2 * hp; ++k) {
      for (int i = 0; i < 2 * hp; ++i) block(i, k) = H_(vars[static_cast<size_t>(i)], vars[static_cast<size_t>(k)]);
    }
  }
  axis_sum_.resize(2 * hp);
  axis_total_.resize(2 * hp);
}

// out = H w with the same bits as Eigen's `out.noalias() = H_ * w` (Eigen 3.4's column-major
// matrix-vector product: per row, the columns in consecutive blocks of block_cols, each block
// summed from +0 in column order, c = a w_j + c, then added to the row's total, which starts at
// +0), leaving out the entries between two axes, which are exactly zero: a product 0 w_j = ±0
// added to a sum never changes it (a sum started at +0 is never -0), so only the axis' own
// columns count, a third of the work. A non-finite w takes the dense product (0 · inf).
// problem_test checks the bits against Eigen's product.
void CornerProblem::HessianTimes(const double* w, Eigen::VectorXd& out) const {
  const Eigen::Map<const Eigen::VectorXd> wv(w, n_);
  if (!h_per_axis_ || !wv.allFinite()) {
    out.noalias() = H_ * wv;
    return;
  }
  out.resize(n_);
  const int block_cols = n_ < 128 ? n_ : (n_ * static_cast<int>(sizeof(double)) < 32000 ? 16 : 4);
  for (int a = 0; a < 3; ++a) {
    const std::vector<int>& vars = axis_vars_[static_cast<size_t>(a)];
    const Eigen::MatrixXd& block = axis_blocks_[static_cast<size_t>(a)];
    const int size = static_cast<int>(vars.size());
    double* total = axis_total_.data();
    double* sum = axis_sum_.data();
    std::fill(total, total + size, 0.0);
    int k = 0;
    for (int j0 = 0; j0 < n_ && k < size; j0 += block_cols) {
      const int j1 = std::min(j0 + block_cols, n_);
      if (vars[static_cast<size_t>(k)] >= j1) continue;  // no column of this axis: adds +0
      std::fill(sum, sum + size, 0.0);
      int k_end = k;
      while (k_end < size && vars[static_cast<size_t>(k_end)] < j1) ++k_end;
      // Four columns per pass over the rows, added one after the other as above.
      for (; k + 4 <= k_end; k += 4) {
        const double w0 = w[vars[static_cast<size_t>(k)]], w1 = w[vars[static_cast<size_t>(k + 1)]];
        const double w2 = w[vars[static_cast<size_t>(k + 2)]], w3 = w[vars[static_cast<size_t>(k + 3)]];
        const double *c0 = block.col(k).data(), *c1 = block.col(k + 1).data();
        const double *c2 = block.col(k + 2).data(), *c3 = block.col(k + 3).data();
        for (int i = 0; i < size; ++i) sum[i] = c3[i] * w3 + (c2[i] * w2 + (c1[i] * w1 + (c0[i] * w0 + sum[i])));
      }
      for (; k < k_end; ++k) {
        const double wk = w[vars[static_cast<size_t>(k)]];
        const double* col = block.col(k).data();
        for (int i = 0; i < size; ++i) sum[i] = col[i] * wk + sum[i];
      }
      for (int i = 0; i < size; ++i) total[i] = sum[i] + total[i];
    }
    for (int i = 0; i < size; ++i) out[vars[static_cast<size_t>(i)]] = total[i];
  }
}

void CornerProblem::Update(const Eigen::VectorXd& x0, const Vec6& u_prev,
                           const std::vector<Vec6>& window, const Eigen::Matrix3d& R_WL) {
  const int hp = options_.horizon_steps;
  if (x0.size() != 6 * num_nodes_ || static_cast<int>(window.size()) != hp + 1) {
    throw RuntimeError("CornerProblem::Update: state of " + std::to_string(x0.size()) +
                       " entries and window of " + std::to_string(window.size()) +
                       " rows; expected " + std::to_string(6 * num_nodes_) + " and " +
                       std::to_string(hp + 1));
  }
  window_ = window;
  Vec6 q = options_.q;
  if (options_.adaptive_q != AdaptiveQ::kOff) {
    // eq. (adaptive_Q): β = |r_{k+Hp} - y_k| / (||r_{k+Hp} - y_k|| + ε).
    // Lower corners: nodes 0 and n_cols - 1 (= upper_right - upper_left).
    const int lr = upper_right_ - upper_left_;
    const int n = num_nodes_;
    Vec6 y;
    y << x0[0], x0[lr], x0[n], x0[n + lr], x0[2 * n], x0[2 * n + lr];
    const Vec6 d = window[hp] - y;
    Vec6 beta;
    if (options_.adaptive_q == AdaptiveQ::kJoint) {
      beta = d.cwiseAbs() / (d.norm() + 2.2e-16);
    } else {
      const Eigen::Vector3d dl(d[0], d[2], d[4]), dr(d[1], d[3], d[5]);
      const double nl = dl.norm() + 1e-6, nr = dr.norm() + 1e-6;
      beta << std::abs(d[0]) / nl, std::abs(d[1]) / nr, std::abs(d[2]) / nl, std::abs(d[3]) / nr,
          std::abs(d[4]) / nl, std::abs(d[5]) / nr;
    }
    q = q.cwiseProduct(beta);
    BuildHessian(q);
  }
  // e_free = Φ x0 + c - R: the tracking error when every input is zero.
  free_outputs_ = out_.Phi * x0 + out_.c;
  Eigen::VectorXd e = free_outputs_;
  for (int i = 1; i <= hp; ++i) e.segment<6>(6 * (i - 1)) -= window[i];
  Eigen::VectorXd qe = e;
  for (int i = 0; i < hp; ++i) qe.segment<6>(6 * i) = qe.segment<6>(6 * i).cwiseProduct(q);
  g_.noalias() = 2.0 * out_.Gamma.transpose() * qe;
  c0_ = e.dot(qe);
  if (options_.penalty == Penalty::kDeltaU) {
    // (DU - e0)'𝓡(DU - e0), e0 = [u_{-1}; 0; ...]: D'𝓡e0 = [r ⊙ u_{-1}; 0; ...].
    g_.head<6>() -= 2.0 * options_.r.cwiseProduct(u_prev);
    c0_ += u_prev.dot(options_.r.cwiseProduct(u_prev));
  }
  const int n = num_nodes_;
  const int lr = upper_right_ - upper_left_;
  y0_ << x0[0], x0[lr], x0[n], x0[n + lr], x0[2 * n], x0[2 * n + lr];
  p_upper0_ << x0[upper_left_], x0[upper_right_], x0[n + upper_left_], x0[n + upper_right_],
      x0[2 * n + upper_left_], x0[2 * n + upper_right_];
  d0_ = Eigen::Vector3d(x0[upper_right_] - x0[upper_left_], x0[n + upper_right_] - x0[n + upper_left_],
                        x0[2 * n + upper_right_] - x0[2 * n + upper_left_]);

  if (options_.state_bounds.enabled) {
    // Positions in world: p_W = R_WL p_L per node (the model rotates absolute positions).
    const StateBounds& sb = options_.state_bounds;
    const bool speed = sb.speed_max_m_per_s > 0;
    const int per_step = n * (speed ? 6 : 3);
    state_G_.resize(num_state_rows_, n_);
    state_h_.resize(num_state_rows_);
    state_lo_.resize(num_state_rows_);
    state_hi_.resize(num_state_rows_);
    const Eigen::VectorXd free = state_.Phi * x0 + state_.c;
    const int ns = 6 * n;
    for (int i = 0; i < hp; ++i) {
      for (int k = 0; k < n; ++k) {
        for (int a = 0; a < 3; ++a) {
          const int row = i * per_step + 3 * k + a;
          state_G_.row(row).setZero();
          state_h_[row] = 0;
          for (int b = 0; b < 3; ++b) {
            state_G_.row(row) += R_WL(a, b) * state_.Gamma.row(i * ns + b * n + k);
            state_h_[row] += R_WL(a, b) * free[i * ns + b * n + k];
          }
          state_lo_[row] = sb.position_min_W[a];
          state_hi_[row] = sb.position_max_W[a];
          if (speed) {
            const int vrow = i * per_step + 3 * n + 3 * k + a;
            state_G_.row(vrow) = state_.Gamma.row(i * ns + 3 * n + a * n + k);
            state_h_[vrow] = free[i * ns + 3 * n + a * n + k];
            state_lo_[vrow] = -sb.speed_max_m_per_s;
            state_hi_[vrow] = sb.speed_max_m_per_s;
          }
        }
      }
    }
    con_lb_.tail(num_state_rows_) = state_lo_ - state_h_;
    con_ub_.tail(num_state_rows_) = state_hi_ - state_h_;
  }
}

Eigen::VectorXd CornerProblem::ReferenceGuess() const {
  const int hp = options_.horizon_steps;
  Eigen::VectorXd w(n_);
  for (int j = 0; j < hp; ++j) {
    w.segment<6>(6 * j) = (window_[j + 1] - window_[j]).cwiseMax(-options_.max_step_m).cwiseMin(options_.max_step_m);
  }
  return w;
}

Eigen::VectorXd CornerProblem::ShiftedGuess(const Eigen::VectorXd& previous_w,
                                            const Eigen::Matrix3d& R_new_old) const {
  const int hp = options_.horizon_steps;
  Eigen::VectorXd w(n_);
  for (int j = 0; j < hp; ++j) {
    const int from = std::min(j + 1, hp - 1);
    Eigen::Matrix<double, 6, 1> u = previous_w.segment<6>(6 * from);
    // Rotate per corner: [xL xR yL yR zL zR] -> two 3-vectors.
    const Eigen::Vector3d l(u[0], u[2], u[4]), r(u[1], u[3], u[5]);
    const Eigen::Vector3d lr = R_new_old * l, rr = R_new_old * r;
    w.segment<6>(6 * j) << lr.x(), rr.x(), lr.y(), rr.y(), lr.z(), rr.z();
  }
  return w.cwiseMax(-options_.max_step_m).cwiseMin(options_.max_step_m);
}

std::vector<Vec6> CornerProblem::Inputs(const Eigen::VectorXd& w) const {
  std::vector<Vec6> u(options_.horizon_steps);
  for (int j = 0; j < options_.horizon_steps; ++j) u[j] = w.segment<6>(6 * j);
  return u;
}

double CornerProblem::Objective(const Eigen::VectorXd& w) const {
  return 0.5 * w.dot(H_ * w) + g_.dot(w) + c0_;
}

Eigen::VectorXd CornerProblem::Gradient(const Eigen::VectorXd& w) const { return H_ * w + g_; }

double CornerProblem::ObjectiveAt(const double* w) const {
  const Eigen::Map<const Eigen::VectorXd> wv(w, n_);
  // The same products and sums as Objective: H w is evaluated into a vector either way.
  HessianTimes(w, hw_);
  w_of_hw_ = wv;
  hw_valid_ = true;
  return 0.5 * wv.dot(hw_) + g_.dot(wv) + c0_;
}

void CornerProblem::GradientInto(const double* w, double* grad) const {
  Eigen::Map<Eigen::VectorXd> out(grad, n_);
  if (hw_valid_ && std::memcmp(w, w_of_hw_.data(), sizeof(double) * static_cast<size_t>(n_)) == 0) {
    out = hw_ + g_;  // = H w + g with H w from ObjectiveAt at this very point
    return;
  }
  HessianTimes(w, hw_);
  out = hw_ + g_;
  hw_valid_ = false;  // hw_ no longer belongs to w_of_hw_
}

Eigen::VectorXd CornerProblem::Constraints(const Eigen::VectorXd& w) const {
  Eigen::VectorXd g(num_constraints());
  ConstraintsInto(w.data(), g.data());
  return g;
}

void CornerProblem::ConstraintsInto(const double* w, double* out) const {
  Eigen::Vector3d a = d0_;
  const double l2 = options_.link_length_m * options_.link_length_m;
  for (int i = 0; i < num_link_; ++i) {
    // a_i = d0 + Σ_{j<=i-1} (u_R,j - u_L,j): the corner distance after step i (1-based i+1).
    for (int ax = 0; ax < 3; ++ax) a[ax] += w[Var(i, 2 * ax + 1)] - w[Var(i, 2 * ax)];
    out[i] = a.squaredNorm() - l2;
  }
  if (num_state_rows_ > 0) {
    Eigen::Map<Eigen::VectorXd>(out + num_link_, num_state_rows_).noalias() =
        state_G_ * Eigen::Map<const Eigen::VectorXd>(w, n_);
  }
}

Eigen::MatrixXd CornerProblem::Jacobian(const Eigen::VectorXd& w) const {
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> J(num_constraints(), n_);
  JacobianInto(w.data(), J.data());
  return J;
}

void CornerProblem::JacobianInto(const double* w, double* jac) const {
  Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> J(jac, num_constraints(), n_);
  Eigen::Vector3d a = d0_;
  for (int i = 0; i < num_link_; ++i) {
    // Row i is non-zero on the steps 0..i only; the loop below writes every entry of those.
    J.row(i).tail(n_ - Var(i + 1, 0)).setZero();
    for (int ax = 0; ax < 3; ++ax) a[ax] += w[Var(i, 2 * ax + 1)] - w[Var(i, 2 * ax)];
    for (int j = 0; j <= i; ++j) {
      for (int ax = 0; ax < 3; ++ax) {
        J(i, Var(j, 2 * ax + 1)) = 2.0 * a[ax];
        J(i, Var(j, 2 * ax)) = -2.0 * a[ax];
      }
    }
  }
  if (num_state_rows_ > 0) J.bottomRows(num_state_rows_) = state_G_;
}

Eigen::MatrixXd CornerProblem::LagrangianHessian(const Eigen::VectorXd& w, double obj_factor,
                                                 const Eigen::VectorXd& lambda) const {
  Eigen::MatrixXd Hl(n_, n_);
  LagrangianHessianInto(w.data(), obj_factor, lambda.data(), Hl.data());
  return Hl;
}

void CornerProblem::LagrangianHessianInto(const double* /*w*/, double obj_factor, const double* lambda,
                                          double* hess) const {
  Eigen::Map<Eigen::MatrixXd> Hl(hess, n_, n_);
  if (num_link_ == 0) {
    Hl = obj_factor * H_;
    return;
  }
  // ∇² of λ_i ||a_i||²: 2 λ_i S_i'S_i; the pair (step j, step j', same axis) appears in every
  // constraint i > max(j, j') (0-based constraint i covers steps 0..i): weight
  // 2 Λ(max(j, j')) s s' with Λ(m) = Σ_{i >= m} λ_i and s = +1 (R), -1 (L). Every entry gets
  // one update, so the loops run column by column (the matrix is column-major), each column
  // written as obj_factor H first, while it is in cache (the loops cover every column).
  const int hp = options_.horizon_steps;
  std::vector<double>& tail = lambda_tail_;
  tail.assign(static_cast<size_t>(hp + 1), 0.0);
  for (int i = hp - 1; i >= 0; --i) tail[i] = tail[i + 1] + (i < num_link_ ? lambda[i] : 0.0);
  for (int jp = 0; jp < hp; ++jp) {
    for (int ax = 0; ax < 3; ++ax) {
      Hl.col(Var(jp, 2 * ax)) = obj_factor * H_.col(Var(jp, 2 * ax));
      Hl.col(Var(jp, 2 * ax + 1)) = obj_factor * H_.col(Var(jp, 2 * ax + 1));
      double* col_l = hess + static_cast<size_t>(Var(jp, 2 * ax)) * n_;
      double* col_r = hess + static_cast<size_t>(Var(jp, 2 * ax + 1)) * n_;
      for (int j = 0; j < hp; ++j) {
        const double weight = 2.0 * tail[std::max(j, jp)];
        col_r[Var(j, 2 * ax + 1)] += weight;
        col_l[Var(j, 2 * ax)] += weight;
        col_l[Var(j, 2 * ax + 1)] -= weight;
        col_r[Var(j, 2 * ax)] -= weight;
      }
    }
  }
}

Eigen::VectorXd CornerProblem::PredictOutputs(const Eigen::VectorXd& w) const {
  return free_outputs_ + out_.Gamma * w;
}

double CornerProblem::MaxLinkError(const Eigen::VectorXd& w) const {
  Eigen::Vector3d a = d0_;
  double worst = 0;
  for (int i = 0; i < options_.horizon_steps; ++i) {
    for (int ax = 0; ax < 3; ++ax) a[ax] += w[Var(i, 2 * ax + 1)] - w[Var(i, 2 * ax)];
    worst = std::max(worst, std::abs(a.norm() - options_.link_length_m));
  }
  return worst;
}

double CornerProblem::MaxViolation(const Eigen::VectorXd& w) const {
  double v = 0;
  for (int i = 0; i < n_; ++i) v = std::max({v, var_lb_[i] - w[i], w[i] - var_ub_[i]});
  const Eigen::VectorXd g = Constraints(w);
  for (int i = 0; i < g.size(); ++i) v = std::max({v, con_lb_[i] - g[i], g[i] - con_ub_[i]});
  return v;
}

namespace {

CornerProblem& P(void* user) { return *static_cast<CornerProblem*>(user); }

int32_t EvalF(void* user, const double* w, double* f) {
  *f = P(user).ObjectiveAt(w);
  return std::isfinite(*f) ? 0 : 1;
}
int32_t EvalGrad(void* user, const double* w, double* grad) {
  P(user).GradientInto(w, grad);
  return 0;
}
int32_t EvalG(void* user, const double* w, double* g) {
  P(user).ConstraintsInto(w, g);
  return 0;
}
int32_t EvalJac(void* user, const double* w, double* jac) {
  P(user).JacobianInto(w, jac);
  return 0;
}
int32_t EvalHess(void* user, const double* w, double obj_factor, const double* lambda,
                 double* hess) {
  P(user).LagrangianHessianInto(w, obj_factor, lambda, hess);
  return 0;
}

}  // namespace

int32_t CornerProblem::ShouldStop(void* user) {
  const CornerProblem& p = P(user);
  return p.stop_fn_ != nullptr ? p.stop_fn_(p.stop_user_) : 0;
}

clothmpc_problem CornerProblem::View(const double* initial_guess, double time_limit_s,
                                     int32_t (*should_stop)(void*), void* stop_user) {
  clothmpc_problem p{};
  p.struct_size = sizeof(p);
  p.num_vars = n_;
  p.num_constraints = num_constraints();
  p.var_lb = var_lb_.data();
  p.var_ub = var_ub_.data();
  p.con_lb = con_lb_.data();
  p.con_ub = con_ub_.data();
  p.initial_guess = initial_guess;
  p.initial_multipliers = nullptr;
  p.var_group = var_group_.data();
  p.num_groups = 3;
  // The Lagrangian Hessian is block-diagonal per axis: the local-frame dynamics are separable
  // per axis (blkdiag(kx, ky, kz) ⊗ L̃), Q and R are diagonal, and the link is a sum over axes.
  p.flags = (options_.adaptive_q == AdaptiveQ::kOff ? CLOTHMPC_PROBLEM_HESSIAN_CONSTANT : 0u) |
            CLOTHMPC_PROBLEM_GROUP_SEPARABLE | CLOTHMPC_PROBLEM_CONSTRAINTS_QUADRATIC;
  p.time_limit_s = time_limit_s;
  p.user = this;
  p.eval_f = &EvalF;
  p.eval_grad_f = &EvalGrad;
  p.eval_g = &EvalG;
  p.eval_jac_g = &EvalJac;
  p.eval_hess_lag = &EvalHess;
  stop_fn_ = should_stop;
  stop_user_ = stop_user;
  p.should_stop = should_stop != nullptr ? &ShouldStop : nullptr;
  return p;
}

}  // namespace clothmpc::mpc
