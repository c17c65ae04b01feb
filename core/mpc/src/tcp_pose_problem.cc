#include "clothmpc/mpc/tcp_pose_problem.h"

#include <cmath>

#include "clothmpc/common/error.h"

namespace clothmpc::mpc {

namespace {

ProblemOptions WithoutLink(ProblemOptions o) {
  o.link = Link::kOff;
  return o;
}

// Interleaved index of axis a (0..2), corner (0 = L, 1 = R) in a 6-block.
inline int Idx(int a, int corner) { return 2 * a + corner; }

}  // namespace

struct TcpPoseProblem::Geometry {
  Eigen::VectorXd P;                // 6Hp: P_1..P_Hp
  std::vector<Eigen::Vector3d> e_psi, e_theta, e_pp, e_pt, e_tt;  // per i = 1..Hp
};

TcpPoseProblem::TcpPoseProblem(const LinearModel& com, const ProblemOptions& options)
    : hp_(options.horizon_steps),
      half_width_(0.5 * options.link_length_m),
      corners_(com, WithoutLink(options)) {
  if (options.state_bounds.enabled) {
    throw InputError("state bounds are not available with the tcp_pose parametrisation");
  }
  const int n = 6 * hp_;
  T_ = Eigen::MatrixXd::Identity(n, n);
  for (int j = 1; j < hp_; ++j) T_.block<6, 6>(6 * j, 6 * (j - 1)) = -Eigen::Matrix<double, 6, 6>::Identity();
  HP_ = T_.transpose() * corners_.hessian() * T_;
  var_lb_.resize(5 * hp_);
  var_ub_.resize(5 * hp_);
  const double ang = 2.0 * options.max_step_m / options.link_length_m;
  for (int j = 0; j < hp_; ++j) {
    var_ub_.segment<5>(5 * j) << options.max_step_m, options.max_step_m, options.max_step_m, ang, ang;
  }
  var_lb_ = -var_ub_;
}

void TcpPoseProblem::Update(const Eigen::VectorXd& x0, const Vec6& u_prev,
                            const std::vector<Vec6>& window, const Eigen::Matrix3d& R_WL) {
  corners_.Update(x0, u_prev, window, R_WL);
  if (corners_.options().adaptive_q != AdaptiveQ::kOff) {
    HP_ = T_.transpose() * corners_.hessian() * T_;
  }
  window_ = window;
  p0_ = corners_.InitialInputs();
  const Eigen::Vector3d d(p0_[1] - p0_[0], p0_[3] - p0_[2], p0_[5] - p0_[4]);
  psi0_ = std::atan2(d.y(), d.x());
  theta0_ = std::atan2(d.z(), std::hypot(d.x(), d.y()));
}

TcpPoseProblem::Geometry TcpPoseProblem::Evaluate(const Eigen::VectorXd& w) const {
  Geometry g;
  g.P.resize(6 * hp_);
  Eigen::Vector3d c(0.5 * (p0_[0] + p0_[1]), 0.5 * (p0_[2] + p0_[3]), 0.5 * (p0_[4] + p0_[5]));
  double psi = psi0_, theta = theta0_;
  for (int i = 1; i <= hp_; ++i) {
    const int j = i - 1;  // P_i depends on the variables of steps 0..i-1
    c += w.segment<3>(5 * j);
    psi += w[5 * j + 3];
    theta += w[5 * j + 4];
    const double cp = std::cos(psi), sp = std::sin(psi), ct = std::cos(theta), st = std::sin(theta);
    const Eigen::Vector3d e(ct * cp, ct * sp, st);
    for (int a = 0; a < 3; ++a) {
      g.P[6 * j + Idx(a, 0)] = c[a] - half_width_ * e[a];
      g.P[6 * j + Idx(a, 1)] = c[a] + half_width_ * e[a];
    }
    g.e_psi.emplace_back(-ct * sp, ct * cp, 0.0);
    g.e_theta.emplace_back(-st * cp, -st * sp, ct);
    g.e_pp.emplace_back(-ct * cp, -ct * sp, 0.0);
    g.e_pt.emplace_back(st * sp, -st * cp, 0.0);
    g.e_tt.emplace_back(-ct * cp, -ct * sp, -st);
  }
  return g;
}

std::vector<Vec6> TcpPoseProblem::Inputs(const Eigen::VectorXd& w) const {
  const Geometry g = Evaluate(w);
  std::vector<Vec6> u(hp_);
  Vec6 prev = p0_;
  for (int j = 0; j < hp_; ++j) {
    const Vec6 p = g.P.segment<6>(6 * j);
    u[j] = p - prev;
    prev = p;
  }
  return u;
}

namespace {
Eigen::VectorXd Stack(const std::vector<Vec6>& u) {
  Eigen::VectorXd v(6 * u.size());
  for (size_t j = 0; j < u.size(); ++j) v.segment<6>(6 * j) = u[j];
  return v;
}
}  // namespace

double TcpPoseProblem::Objective(const Eigen::VectorXd& w) const {
  return corners_.Objective(Stack(Inputs(w)));
}

Eigen::VectorXd TcpPoseProblem::Gradient(const Eigen::VectorXd& w) const {
  const Geometry g = Evaluate(w);
  const Eigen::VectorXd U = Stack(Inputs(w));
  const Eigen::VectorXd gP = T_.transpose() * corners_.Gradient(U);  // ∂J/∂P
  Eigen::VectorXd grad = Eigen::VectorXd::Zero(5 * hp_);
  // Tail sums: variables of step j move every P_i with i > j (0-based: blocks j..Hp-1).
  Eigen::Vector3d acc_c = Eigen::Vector3d::Zero();
  double acc_psi = 0, acc_theta = 0;
  for (int j = hp_ - 1; j >= 0; --j) {
    for (int a = 0; a < 3; ++a) {
      const double gl = gP[6 * j + Idx(a, 0)], gr = gP[6 * j + Idx(a, 1)];
      acc_c[a] += gl + gr;
      acc_psi += half_width_ * (gr - gl) * g.e_psi[j][a];
      acc_theta += half_width_ * (gr - gl) * g.e_theta[j][a];
    }
    grad.segment<3>(5 * j) = acc_c;
    grad[5 * j + 3] = acc_psi;
    grad[5 * j + 4] = acc_theta;
  }
  return grad;
}

Eigen::MatrixXd TcpPoseProblem::Hessian(const Eigen::VectorXd& w) const {
  const Geometry g = Evaluate(w);
  const int nv = 5 * hp_;
  // Gauss-Newton part JP' (T'HT) JP with JP = ∂P/∂w.
  Eigen::MatrixXd JP = Eigen::MatrixXd::Zero(6 * hp_, nv);
  for (int i = 0; i < hp_; ++i) {
    for (int j = 0; j <= i; ++j) {
      for (int a = 0; a < 3; ++a) {
        JP(6 * i + Idx(a, 0), 5 * j + a) = 1.0;
        JP(6 * i + Idx(a, 1), 5 * j + a) = 1.0;
        JP(6 * i + Idx(a, 0), 5 * j + 3) = -half_width_ * g.e_psi[i][a];
        JP(6 * i + Idx(a, 1), 5 * j + 3) = half_width_ * g.e_psi[i][a];
        JP(6 * i + Idx(a, 0), 5 * j + 4) = -half_width_ * g.e_theta[i][a];
        JP(6 * i + Idx(a, 1), 5 * j + 4) = half_width_ * g.e_theta[i][a];
      }
    }
  }
  Eigen::MatrixXd H = JP.transpose() * HP_ * JP;
  // Curvature of the direction: Σ_i h λ_i·∇²e_i on the angle variables of steps j, j' < i.
  const Eigen::VectorXd gP = T_.transpose() * corners_.Gradient(Stack(Inputs(w)));
  std::vector<Eigen::Matrix2d> tail(hp_ + 1, Eigen::Matrix2d::Zero());
  for (int i = hp_ - 1; i >= 0; --i) {
    Eigen::Matrix2d M = Eigen::Matrix2d::Zero();
    for (int a = 0; a < 3; ++a) {
      const double lam = half_width_ * (gP[6 * i + Idx(a, 1)] - gP[6 * i + Idx(a, 0)]);
      M(0, 0) += lam * g.e_pp[i][a];
      M(0, 1) += lam * g.e_pt[i][a];
      M(1, 1) += lam * g.e_tt[i][a];
    }
    M(1, 0) = M(0, 1);
    tail[i] = tail[i + 1] + M;
  }
  for (int j = 0; j < hp_; ++j) {
    for (int jp = 0; jp < hp_; ++jp) H.block<2, 2>(5 * j + 3, 5 * jp + 3) += tail[std::max(j, jp)];
  }
  return H;
}

Eigen::VectorXd TcpPoseProblem::ReferenceGuess() const {
  // Follow the reference: the centre moves with the reference midpoint, the direction turns
  // with the reference corner line.
  Eigen::VectorXd w(5 * hp_);
  auto angles = [](const Vec6& r, double* psi, double* theta) {
    const Eigen::Vector3d d(r[1] - r[0], r[3] - r[2], r[5] - r[4]);
    *psi = std::atan2(d.y(), d.x());
    *theta = std::atan2(d.z(), std::hypot(d.x(), d.y()));
  };
  for (int j = 0; j < hp_; ++j) {
    const Vec6 dr = window_[j + 1] - window_[j];
    w.segment<3>(5 * j) << 0.5 * (dr[0] + dr[1]), 0.5 * (dr[2] + dr[3]), 0.5 * (dr[4] + dr[5]);
    double p0, t0, p1, t1;
    angles(window_[j], &p0, &t0);
    angles(window_[j + 1], &p1, &t1);
    w[5 * j + 3] = std::remainder(p1 - p0, 2 * M_PI);
    w[5 * j + 4] = t1 - t0;
  }
  return w.cwiseMax(var_lb_).cwiseMin(var_ub_);
}

Eigen::VectorXd TcpPoseProblem::ShiftedGuess(const Eigen::VectorXd& previous_w,
                                             const Eigen::Matrix3d& R_new_old) const {
  Eigen::VectorXd w(5 * hp_);
  for (int j = 0; j < hp_; ++j) {
    const int from = std::min(j + 1, hp_ - 1);
    w.segment<3>(5 * j) = R_new_old * previous_w.segment<3>(5 * from);
    w.segment<2>(5 * j + 3) = previous_w.segment<2>(5 * from + 3);
  }
  return w.cwiseMax(var_lb_).cwiseMin(var_ub_);
}

namespace {

TcpPoseProblem& P(void* user) { return *static_cast<TcpPoseProblem*>(user); }

int32_t EvalF(void* user, const double* w, double* f) {
  *f = P(user).Objective(Eigen::Map<const Eigen::VectorXd>(w, P(user).num_vars()));
  return std::isfinite(*f) ? 0 : 1;
}
int32_t EvalGrad(void* user, const double* w, double* grad) {
  const int n = P(user).num_vars();
  Eigen::Map<Eigen::VectorXd>(grad, n) = P(user).Gradient(Eigen::Map<const Eigen::VectorXd>(w, n));
  return 0;
}
int32_t EvalNothing(void*, const double*, double*) { return 0; }
int32_t EvalHess(void* user, const double* w, double obj_factor, const double*, double* hess) {
  const int n = P(user).num_vars();
  Eigen::Map<Eigen::MatrixXd>(hess, n, n) =
      obj_factor * P(user).Hessian(Eigen::Map<const Eigen::VectorXd>(w, n));
  return 0;
}

}  // namespace

int32_t TcpPoseProblem::ShouldStop(void* user) {
  const TcpPoseProblem& p = P(user);
  return p.stop_fn_ != nullptr ? p.stop_fn_(p.stop_user_) : 0;
}

clothmpc_problem TcpPoseProblem::View(const double* initial_guess, double time_limit_s,
                                      int32_t (*should_stop)(void*), void* stop_user) {
  clothmpc_problem p{};
  p.struct_size = sizeof(p);
  p.num_vars = num_vars();
  p.num_constraints = 0;
  p.var_lb = var_lb_.data();
  p.var_ub = var_ub_.data();
  p.con_lb = nullptr;
  p.con_ub = nullptr;
  p.initial_guess = initial_guess;
  p.var_group = nullptr;  // the angles couple the axes
  p.num_groups = 0;
  p.flags = 0;
  p.time_limit_s = time_limit_s;
  p.user = this;
  p.eval_f = &EvalF;
  p.eval_grad_f = &EvalGrad;
  p.eval_g = &EvalNothing;
  p.eval_jac_g = &EvalNothing;
  p.eval_hess_lag = &EvalHess;
  stop_fn_ = should_stop;
  stop_user_ = stop_user;
  p.should_stop = should_stop != nullptr ? &ShouldStop : nullptr;
  return p;
}

}  // namespace clothmpc::mpc
