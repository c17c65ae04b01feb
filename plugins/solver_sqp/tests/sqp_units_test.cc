// Tests of solver/sqp's parts that need no MPC problem: its settings' messages and its QP
// (the dual active-set method) on small strictly convex QPs against brute force. The solver on
// the MPC problems of the closed loop is tests/integration/sqp_solver_test.cc.
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "block_qp.h"
#include "cpu_check.h"
#include "sqp_solver.h"

namespace clothmpc::solver_sqp {
namespace {

using nlohmann::json;
using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
constexpr double kInf = std::numeric_limits<double>::infinity();

// ---------------------------------------------------------------------------------------------
// Settings.
// ---------------------------------------------------------------------------------------------

std::string CreateError(const json& entry) {
  try {
    SqpSolver solver(entry, sdk::Context{});
  } catch (const sdk::Error& e) {
    return e.what();
  }
  return "no error";
}

TEST(SqpSettings, RejectsBadEntriesNamingTheKey) {
  EXPECT_EQ(CreateError({{"tolerance", 1e-6}}),
            "solver/sqp: unknown key /tolerance (did you mean \"tol\"?); known keys: active_set_warm_start, hessian, "
            "max_iter, tol.");
  EXPECT_EQ(CreateError({{"tol", 0}}), "solver/sqp: /tol = 0; expected a number in (0, 1).");
  EXPECT_EQ(CreateError({{"max_iter", -1}}),
            "solver/sqp: /max_iter = -1; expected an integer in [0, 1000000].");
  EXPECT_EQ(CreateError({{"hessian", "bfgs"}}),
            "solver/sqp: /hessian = \"bfgs\"; expected one of \"exact\", \"objective\".");
  EXPECT_EQ(CreateError({{"active_set_warm_start", 1}}),
            "solver/sqp: /active_set_warm_start = 1; expected true or false.");
  EXPECT_EQ(CreateError(json::array()),
            "solver/sqp: the component entry is []; expected a JSON object.");
}

// ---------------------------------------------------------------------------------------------
// The processor check of a build for AVX2 + FMA (CLOTHMPC_SIMD).
// ---------------------------------------------------------------------------------------------

TEST(CpuCheck, NamesWhatTheProcessorLacksForTheBuild) {
  EXPECT_EQ(MissingInstructions(true, false, false), "AVX2 and FMA");
  EXPECT_EQ(MissingInstructions(true, true, false), "FMA");
  EXPECT_EQ(MissingInstructions(true, false, true), "AVX2");
  EXPECT_EQ(MissingInstructions(true, true, true), "");
  // A baseline build needs nothing.
  EXPECT_EQ(MissingInstructions(false, false, false), "");
}

TEST(CpuCheck, TheMachineThatBuiltTheKernelsRunsThem) {
  // With CLOTHMPC_SIMD=auto the kernels are built for what this machine has, so the plug-in's
  // check passes wherever the suite runs on its build machine.
  EXPECT_NO_THROW(RequireBuiltInstructions());
}

// ---------------------------------------------------------------------------------------------
// The QP alone against brute force: every combination of active constraints of a small
// strictly convex QP, the unique one that is primal and dual feasible.
// ---------------------------------------------------------------------------------------------

struct SmallQp {
  Eigen::MatrixXd W;  // block-diagonal in `groups`
  Eigen::VectorXd c, lo, hi, row_lo, row_hi;
  RowMajor J;
  std::vector<int32_t> groups;
};

SmallQp RandomQp(std::mt19937& rng, int n, int rows) {
  std::normal_distribution<double> normal(0.0, 1.0);
  SmallQp q;
  q.groups.resize(static_cast<size_t>(n));
  for (int j = 0; j < n; ++j) q.groups[j] = j % 2;
  q.W = Eigen::MatrixXd::Zero(n, n);
  for (int g = 0; g < 2; ++g) {
    std::vector<int> vars;
    for (int j = g; j < n; j += 2) vars.push_back(j);
    Eigen::MatrixXd B(vars.size(), vars.size());
    for (int a = 0; a < B.rows(); ++a)
      for (int b = 0; b < B.cols(); ++b) B(a, b) = normal(rng);
    const Eigen::MatrixXd S =
        B * B.transpose() + 0.3 * Eigen::MatrixXd::Identity(B.rows(), B.rows());
    for (size_t a = 0; a < vars.size(); ++a)
      for (size_t b = 0; b < vars.size(); ++b) q.W(vars[a], vars[b]) = S(a, b);
  }
  q.c.resize(n);
  for (int j = 0; j < n; ++j) q.c[j] = 3.0 * normal(rng);
  q.lo = Eigen::VectorXd::Constant(n, -1.0);
  q.hi = Eigen::VectorXd::Constant(n, 1.0);
  q.lo[0] = -kInf;  // one free side
  q.J.resize(rows, n);
  q.row_lo.resize(rows);
  q.row_hi.resize(rows);
  for (int i = 0; i < rows; ++i) {
    for (int j = 0; j < n; ++j) q.J(i, j) = normal(rng);
    if (i == 0) {
      q.row_lo[i] = q.row_hi[i] = 0.3 * normal(rng);  // an equality
    } else {
      q.row_lo[i] = -0.5 + 0.2 * normal(rng);
      q.row_hi[i] = i == 1 ? kInf : 0.5 + 0.2 * normal(rng);
    }
  }
  return q;
}

// Enumerates active sets: each bound lower/upper/inactive, each inequality row likewise.
Eigen::VectorXd BruteForce(const SmallQp& q, bool* found) {
  const int n = static_cast<int>(q.c.size()), m = static_cast<int>(q.J.rows());
  const int total = n + m;
  std::vector<int> choice(static_cast<size_t>(total), -1);
  *found = false;
  Eigen::VectorXd best;
  for (;;) {
    // Build the EQP: rows always include the equalities.
    std::vector<Eigen::VectorXd> normals;
    std::vector<double> rhs;
    bool valid = true;
    for (int j = 0; j < n && valid; ++j) {
      if (choice[j] == 0) continue;
      const double b = choice[j] < 0 ? q.lo[j] : q.hi[j];
      if (!std::isfinite(b)) valid = false;
      normals.push_back(Eigen::VectorXd::Unit(n, j));
      rhs.push_back(b);
    }
    for (int i = 0; i < m && valid; ++i) {
      const bool equality = q.row_lo[i] == q.row_hi[i];
      if (equality && choice[n + i] != 0) valid = false;
      if (!equality && choice[n + i] == 0) continue;
      const double b = equality ? q.row_lo[i] : choice[n + i] < 0 ? q.row_lo[i] : q.row_hi[i];
      if (!std::isfinite(b)) valid = false;
      normals.push_back(q.J.row(i).transpose());
      rhs.push_back(b);
    }
    if (valid && static_cast<int>(normals.size()) <= n) {
      const int k = static_cast<int>(normals.size());
      Eigen::MatrixXd K = Eigen::MatrixXd::Zero(n + k, n + k);
      Eigen::VectorXd r(n + k);
      K.topLeftCorner(n, n) = q.W;
      r.head(n) = -q.c;
      for (int a = 0; a < k; ++a) {
        K.block(n + a, 0, 1, n) = normals[a].transpose();
        K.block(0, n + a, n, 1) = normals[a];
        r[n + a] = rhs[a];
      }
      Eigen::FullPivLU<Eigen::MatrixXd> lu(K);
      if (lu.isInvertible()) {
        const Eigen::VectorXd s = lu.solve(r);
        const Eigen::VectorXd x = s.head(n);
        // W x + c + N μ = 0: a lower side needs μ <= 0, an upper side μ >= 0.
        bool ok = true;
        int a = 0;
        for (int j = 0; j < n; ++j) {
          if (choice[j] != 0) {
            ok = ok && choice[j] * s[n + a] >= -1e-12;
            ++a;
          } else
            ok = ok && x[j] >= q.lo[j] - 1e-12 && x[j] <= q.hi[j] + 1e-12;
        }
        for (int i = 0; i < m; ++i) {
          const bool equality = q.row_lo[i] == q.row_hi[i];
          const double v = q.J.row(i).dot(x);
          if (equality) {
            ++a;
            continue;
          }
          if (choice[n + i] != 0) {
            ok = ok && choice[n + i] * s[n + a] >= -1e-12;
            ++a;
          } else
            ok = ok && v >= q.row_lo[i] - 1e-12 && v <= q.row_hi[i] + 1e-12;
        }
        if (ok) {
          *found = true;
          best = x;
        }
      }
    }
    int pos = 0;
    while (pos < total && choice[pos] == 1) choice[pos++] = -1;
    if (pos == total) break;
    ++choice[pos];
  }
  return best;
}

TEST(DualActiveSetQp, MatchesBruteForceOnRandomQps) {
  std::mt19937 rng(20261213);
  int solved = 0;
  for (int trial = 0; trial < 40; ++trial) {
    SCOPED_TRACE("trial " + std::to_string(trial));
    const SmallQp q = RandomQp(rng, 6, 3);
    bool found = false;
    const Eigen::VectorXd expected = BruteForce(q, &found);
    for (bool grouped : {true, false}) {
      const Partition part =
          grouped ? Partition::FromGroups(q.groups.data(), 6, 2) : Partition::Single(6);
      BlockCholesky chol;
      chol.Reset(part);
      for (int g = 0; g < part.num_groups(); ++g) {
        Eigen::MatrixXd block(part.size(g), part.size(g));
        for (int a = 0; a < part.size(g); ++a)
          for (int b = 0; b < part.size(g); ++b)
            block(a, b) = q.W(part.vars(g)[a], part.vars(g)[b]);
        ASSERT_TRUE(chol.FactorGroup(g, block));
      }
      QpData data;
      data.c = q.c.data();
      data.bound_lo = q.lo.data();
      data.bound_hi = q.hi.data();
      data.m = 3;
      data.J = q.J.data();
      data.row_lo = q.row_lo.data();
      data.row_hi = q.row_hi.data();
      DualActiveSetQp qp;
      const DualActiveSetQp::Status status = qp.Solve(chol, data);
      if (!found) {
        EXPECT_EQ(status, DualActiveSetQp::Status::kInfeasible);
        continue;
      }
      ASSERT_EQ(status, DualActiveSetQp::Status::kOptimal);
      // A well-conditioned 6-variable QP: agreement to 1e-9.
      EXPECT_LE((qp.d() - expected).lpNorm<Eigen::Infinity>(), 1e-9);
      // Warm-started from a wrong active set (every upper bound), the same answer.
      std::vector<ActiveItem> wrong;
      for (int j = 0; j < 6; ++j) wrong.push_back({ActiveItem::kBound, ActiveItem::kUpper, j});
      data.warm = &wrong;
      ASSERT_EQ(qp.Solve(chol, data), DualActiveSetQp::Status::kOptimal);
      EXPECT_LE((qp.d() - expected).lpNorm<Eigen::Infinity>(), 1e-9);
      ++solved;
    }
  }
  EXPECT_GE(solved, 40);  // most random instances are feasible
}

TEST(DualActiveSetQp, ReportsAnInfeasibleQp) {
  // x0 + x1 = 3 with |x| <= 1.
  const int32_t groups[2] = {0, 1};
  const Partition part = Partition::FromGroups(groups, 2, 2);
  BlockCholesky chol;
  chol.Reset(part);
  ASSERT_TRUE(chol.FactorGroup(0, Eigen::MatrixXd::Identity(1, 1)));
  ASSERT_TRUE(chol.FactorGroup(1, Eigen::MatrixXd::Identity(1, 1)));
  const double c[2] = {0, 0}, lo[2] = {-1, -1}, hi[2] = {1, 1}, J[2] = {1, 1}, r[1] = {3};
  QpData data;
  data.c = c;
  data.bound_lo = lo;
  data.bound_hi = hi;
  data.m = 1;
  data.J = J;
  data.row_lo = r;
  data.row_hi = r;
  DualActiveSetQp qp;
  EXPECT_EQ(qp.Solve(chol, data), DualActiveSetQp::Status::kInfeasible);
}

}  // namespace
}  // namespace clothmpc::solver_sqp
