#include <gtest/gtest.h>

#include <random>

#include "clothmpc/mpc/condensing.h"
#include "clothmpc/mpc/controller.h"
#include "clothmpc/mpc/problem.h"
#include "clothmpc/mpc/tcp_pose_problem.h"

namespace clothmpc::mpc {
namespace {

// A random linear model with the COM's structure on a 3x3 grid: B drives the positions of
// the upper corners (nodes 6 and 8), C reads the lower corners (nodes 0 and 2).
// separable: A couples only states of the same axis (the COM's structure), so H is
// block-diagonal per axis with exact zeros between the axes.
LinearModel RandomModel(unsigned seed, bool separable = false) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n01(0, 1);
  LinearModel m;
  m.n_rows = m.n_cols = 3;
  const int N = 9, ns = 54;
  m.ts_s = 0.02;
  m.A = Eigen::MatrixXd::Identity(ns, ns);
  for (int i = 0; i < ns; ++i)
    for (int j = 0; j < ns; ++j) {
      const double noise = 0.01 * n01(rng);
      if (!separable || (i / N) % 3 == (j / N) % 3) m.A(i, j) += noise;
    }
  m.B = Eigen::MatrixXd::Zero(ns, 6);
  const int ul = 6, ur = 8;
  const int cc[6] = {ul, ur, N + ul, N + ur, 2 * N + ul, 2 * N + ur};
  for (int i = 0; i < 6; ++i) m.B(cc[i], i) = 1;
  m.C = Eigen::MatrixXd::Zero(6, ns);
  const int lc[6] = {0, 2, N, N + 2, 2 * N, 2 * N + 2};
  for (int i = 0; i < 6; ++i) m.C(i, lc[i]) = 1;
  m.f = Eigen::VectorXd::Zero(ns);
  for (int i = 0; i < ns; ++i) m.f[i] = 0.1 * n01(rng);
  return m;
}

struct Fixture {
  LinearModel model = RandomModel(7);
  Eigen::VectorXd x0;
  Vec6 u_prev;
  std::vector<Vec6> window;
  Eigen::VectorXd w;
  explicit Fixture(int hp) {
    std::mt19937 rng(11);
    std::normal_distribution<double> n01(0, 1);
    x0 = Eigen::VectorXd::Zero(54);
    for (int i = 0; i < 54; ++i) x0[i] = 0.1 * n01(rng);
    // Upper corners 0.3 m apart along x, so the link is nearly satisfied.
    x0[6] = -0.15;
    x0[8] = 0.15;
    x0[9 + 6] = x0[9 + 8] = 0.0;
    x0[18 + 6] = x0[18 + 8] = 0.2;
    for (int i = 0; i < 6; ++i) u_prev[i] = 0.001 * n01(rng);
    for (int i = 0; i <= hp; ++i) {
      Vec6 r;
      for (int c = 0; c < 6; ++c) r[c] = 0.05 * n01(rng);
      window.push_back(r);
    }
    w.resize(6 * hp);
    for (int i = 0; i < 6 * hp; ++i) w[i] = 0.003 * n01(rng);
  }
};

// The cost written directly from the definition: roll the model forward and sum.
double DirectCost(const Fixture& f, const ProblemOptions& o, const Vec6& q) {
  Eigen::VectorXd x = f.x0;
  double J = 0;
  Vec6 prev = f.u_prev;
  for (int i = 0; i < o.horizon_steps; ++i) {
    const Vec6 u = f.w.segment<6>(6 * i);
    x = f.model.A * x + f.model.B * u + f.model.ts_s * f.model.f;
    const Vec6 e = f.model.C * x - f.window[i + 1];
    J += e.dot(q.cwiseProduct(e));
    const Vec6 du = o.penalty == Penalty::kDeltaU ? Vec6(u - prev) : u;
    J += du.dot(o.r.cwiseProduct(du));
    prev = u;
  }
  return J;
}

TEST(Condensing, MatchesAnExplicitRollout) {
  const LinearModel m = RandomModel(3);
  const Prediction p = Condense(m, m.C, 8);
  Fixture f(8);
  Eigen::VectorXd x = f.x0;
  const Eigen::VectorXd Y = p.Phi * f.x0 + p.Gamma * f.w + p.c;
  for (int i = 0; i < 8; ++i) {
    x = m.A * x + m.B * f.w.segment<6>(6 * i) + m.ts_s * m.f;
    // Round-off only: the two computations associate the same sums differently.
    EXPECT_LT((m.C * x - Y.segment<6>(6 * i)).norm(), 1e-12) << "step " << i;
  }
}

class ProblemDerivatives : public ::testing::TestWithParam<std::tuple<Penalty, AdaptiveQ>> {};

TEST_P(ProblemDerivatives, CostEqualsDefinitionAndDerivativesMatchFiniteDifferences) {
  const auto [penalty, adaptive] = GetParam();
  const int hp = 6;
  Fixture f(hp);
  ProblemOptions o;
  o.horizon_steps = hp;
  o.penalty = penalty;
  o.adaptive_q = adaptive;
  o.q << 1, 0.5, 2, 1, 0.7, 1.3;
  o.r << 0.2, 0.3, 0.2, 0.1, 0.4, 0.2;
  CornerProblem prob(f.model, o);
  prob.Update(f.x0, f.u_prev, f.window, Eigen::Matrix3d::Identity());
  Vec6 q = o.q;
  if (adaptive != AdaptiveQ::kOff) {
    // Recompute β independently from the definitions (eq. adaptive_Q).
    const Vec6 d = f.window[hp] - f.model.C * f.x0;
    if (adaptive == AdaptiveQ::kJoint) {
      q = q.cwiseProduct(d.cwiseAbs() / (d.norm() + 2.2e-16));
    } else {
      const double nl = Eigen::Vector3d(d[0], d[2], d[4]).norm() + 1e-6;
      const double nr = Eigen::Vector3d(d[1], d[3], d[5]).norm() + 1e-6;
      for (int c = 0; c < 6; ++c) q[c] *= std::abs(d[c]) / (c % 2 == 0 ? nl : nr);
    }
  }
  // The condensed quadratic must reproduce the rolled-out cost to round-off.
  EXPECT_NEAR(prob.Objective(f.w), DirectCost(f, o, q), 1e-12 * (1 + DirectCost(f, o, q)));

  const double h = 1e-6;
  const Eigen::VectorXd grad = prob.Gradient(f.w);
  const Eigen::MatrixXd J = prob.Jacobian(f.w);
  Eigen::VectorXd lambda = Eigen::VectorXd::LinSpaced(prob.num_constraints(), -1, 2);
  const Eigen::MatrixXd H = prob.LagrangianHessian(f.w, 0.7, lambda);
  for (int v = 0; v < prob.num_vars(); ++v) {
    Eigen::VectorXd wp = f.w, wm = f.w;
    wp[v] += h;
    wm[v] -= h;
    // Central differences: error O(h^2) on smooth functions of size ~1; 1e-6 is generous.
    EXPECT_NEAR(grad[v], (prob.Objective(wp) - prob.Objective(wm)) / (2 * h), 1e-6);
    const Eigen::VectorXd dg = (prob.Constraints(wp) - prob.Constraints(wm)) / (2 * h);
    EXPECT_LT((J.col(v) - dg).norm(), 1e-6) << "var " << v;
    const Eigen::VectorXd dL =
        (0.7 * prob.Gradient(wp) + J.transpose() * Eigen::VectorXd::Zero(J.rows()) -
         0.7 * prob.Gradient(wm)) / (2 * h) +
        (prob.Jacobian(wp).transpose() * lambda - prob.Jacobian(wm).transpose() * lambda) / (2 * h);
    EXPECT_LT((H.col(v) - dL).norm(), 1e-5) << "var " << v;
  }
  EXPECT_LT((H - H.transpose()).norm(), 1e-12);
}

INSTANTIATE_TEST_SUITE_P(
    AllCostVariants, ProblemDerivatives,
    ::testing::Combine(::testing::Values(Penalty::kDeltaU, Penalty::kU),
                       ::testing::Values(AdaptiveQ::kOff, AdaptiveQ::kJoint, AdaptiveQ::kPerCorner)));

TEST(Problem, LinkConstraintIsTheCornerDistance) {
  Fixture f(4);
  ProblemOptions o;
  o.horizon_steps = 4;
  o.link_length_m = 0.3;
  CornerProblem prob(f.model, o);
  prob.Update(f.x0, f.u_prev, f.window, Eigen::Matrix3d::Identity());
  // Moving both corners by the same displacement keeps the distance: the link holds exactly.
  Eigen::VectorXd w = Eigen::VectorXd::Zero(24);
  for (int j = 0; j < 4; ++j) w.segment<6>(6 * j) << 0.01, 0.01, -0.02, -0.02, 0.005, 0.005;
  EXPECT_LT(prob.Constraints(w).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT(prob.MaxLinkError(w), 1e-15);
  // Stretching by 1 cm in x per step: after step i the distance is 0.3 + 0.01 i.
  w.setZero();
  for (int j = 0; j < 4; ++j) w[6 * j + 1] = 0.01;
  const Eigen::VectorXd g = prob.Constraints(w);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(g[i], std::pow(0.3 + 0.01 * (i + 1), 2) - 0.09, 1e-15);
}

// The callbacks' f and ∇f (ObjectiveAt, GradientInto: H w per axis, shared between f and ∇f
// at the same point) give the same bits as Eigen's dense products, for horizons below and
// above Eigen's column blocking (n < 128 in one block, else blocks of 16 columns).
TEST(Problem, CallbackObjectiveAndGradientAreBitIdenticalToTheDenseProducts) {
  for (bool separable : {true, false}) {
    for (int hp : {4, 25, 50}) {
      Fixture f(hp);
      f.model = RandomModel(7, separable);
      ProblemOptions o;
      o.horizon_steps = hp;
      CornerProblem prob(f.model, o);
      prob.Update(f.x0, f.u_prev, f.window, Eigen::Matrix3d::Identity());
      // The test means something only if H has the zeros between axes it is built on.
      if (separable) {
        EXPECT_EQ(prob.hessian()(0, 2), 0.0);
      } else {
        EXPECT_NE(prob.hessian()(0, 2), 0.0);
      }
      std::mt19937 rng(static_cast<unsigned>(hp));
      std::normal_distribution<double> n01(0, 1);
      for (int trial = 0; trial < 5; ++trial) {
        Eigen::VectorXd w(6 * hp);
        for (int i = 0; i < w.size(); ++i) w[i] = 0.003 * n01(rng);
        if (trial == 1) w.setZero();
        Eigen::VectorXd grad(6 * hp), grad_miss(6 * hp);
        // ∇f first (not at the last f's point), then f, then ∇f at f's point.
        prob.GradientInto(w.data(), grad_miss.data());
        const double fv = prob.ObjectiveAt(w.data());
        prob.GradientInto(w.data(), grad.data());
        EXPECT_EQ(fv, prob.Objective(w)) << "hp " << hp << " separable " << separable;
        const Eigen::VectorXd dense = prob.Gradient(w);
        for (int i = 0; i < w.size(); ++i) {
          ASSERT_EQ(grad[i], dense[i]) << "hp " << hp << " separable " << separable << " i " << i;
          ASSERT_EQ(grad_miss[i], dense[i]) << "hp " << hp << " separable " << separable << " i " << i;
        }
      }
    }
  }
}

TEST(Problem, StateBoundRowsArePredictedPositions) {
  Fixture f(3);
  ProblemOptions o;
  o.horizon_steps = 3;
  o.link = Link::kOff;
  o.state_bounds.enabled = true;
  o.state_bounds.position_min_W = Eigen::Vector3d::Constant(-1);
  o.state_bounds.position_max_W = Eigen::Vector3d::Constant(1);
  CornerProblem prob(f.model, o);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  prob.Update(f.x0, f.u_prev, f.window, R);
  ASSERT_EQ(prob.num_constraints(), 3 * 9 * 3);
  // Row (step 1, node 4, world axis y) must be (R x_1)_y with x_1 the rolled-out state.
  Eigen::VectorXd x = f.x0;
  for (int i = 0; i < 2; ++i) x = f.model.A * x + f.model.B * f.w.segment<6>(6 * i) + f.model.ts_s * f.model.f;
  const Eigen::Vector3d p_local(x[4], x[9 + 4], x[18 + 4]);
  const Eigen::VectorXd g = prob.Constraints(f.w);
  const clothmpc_problem view = prob.View(f.w.data(), 0, nullptr, nullptr);
  const int row = 1 * 27 + 3 * 4 + 1;
  // g + h is the world position; con bounds are shifted by h, so compare through the bounds.
  EXPECT_NEAR(g[row] + (o.state_bounds.position_min_W.y() - view.con_lb[row]), (R * p_local).y(), 1e-12);
}

TEST(TcpPose, LinkHoldsByConstructionAndDerivativesAreExact) {
  const int hp = 5;
  Fixture f(hp);
  ProblemOptions o;
  o.horizon_steps = hp;
  o.link_length_m = 0.3;
  o.r = Vec6::Constant(0.2);
  TcpPoseProblem prob(f.model, o);
  prob.Update(f.x0, f.u_prev, f.window, Eigen::Matrix3d::Identity());
  std::mt19937 rng(5);
  std::normal_distribution<double> n01(0, 1);
  Eigen::VectorXd w(5 * hp);
  for (int i = 0; i < w.size(); ++i) w[i] = (i % 5 < 3 ? 0.004 : 0.02) * n01(rng);
  // The corners the variables command stay L apart at every step (up to round-off).
  Vec6 p(f.x0[6], f.x0[8], f.x0[15], f.x0[17], f.x0[24], f.x0[26]);
  for (const Vec6& u : prob.Inputs(w)) {
    p += u;
    EXPECT_NEAR(Eigen::Vector3d(p[1] - p[0], p[3] - p[2], p[5] - p[4]).norm(), 0.3, 1e-14);
  }
  // The cost is the corner problem's cost of the commanded displacements.
  ProblemOptions free = o;
  free.link = Link::kOff;
  CornerProblem corners(f.model, free);
  corners.Update(f.x0, f.u_prev, f.window, Eigen::Matrix3d::Identity());
  Eigen::VectorXd U(6 * hp);
  const std::vector<Vec6> inputs = prob.Inputs(w);
  for (int j = 0; j < hp; ++j) U.segment<6>(6 * j) = inputs[j];
  EXPECT_NEAR(prob.Objective(w), corners.Objective(U), 1e-15);
  const Eigen::VectorXd g = prob.Gradient(w);
  const Eigen::MatrixXd H = prob.Hessian(w);
  const double h = 1e-6;
  for (int v = 0; v < w.size(); ++v) {
    Eigen::VectorXd wp = w, wm = w;
    wp[v] += h;
    wm[v] -= h;
    // Central differences, O(h^2) truncation on a cost of size ~1e-2.
    EXPECT_NEAR(g[v], (prob.Objective(wp) - prob.Objective(wm)) / (2 * h), 1e-8) << v;
    EXPECT_LT((H.col(v) - (prob.Gradient(wp) - prob.Gradient(wm)) / (2 * h)).norm(), 1e-6) << v;
  }
  EXPECT_LT((H - H.transpose()).norm(), 1e-12);
}

}  // namespace
}  // namespace clothmpc::mpc
