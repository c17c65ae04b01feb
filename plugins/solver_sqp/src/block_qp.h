// The QP sub-problem of solver/sqp and the block-diagonal Cholesky factor it runs on.
//
//   min_d ½ d'W d + c'd   s.t.  lo_j <= d_j <= hi_j,  row_lo_i <= J_i d <= row_hi_i
//
// W is block-diagonal in a partition of the variables (the ABI's var_group: one block per
// Cartesian axis for the MPC), so W = blkdiag(L_g L_g') is factorised group by group. In the
// transformed variables v = L'd the QP becomes a least-distance problem
//   min ½||v||² + ĉ'v  s.t.  x_k'v (>= | =) b_k,   ĉ = L⁻¹c,  x_k = L⁻¹ n_k,
// solved by the dual active-set method of Goldfarb and Idnani in range-space form: the active
// normals X_A = L⁻¹N_A are kept with the triangular R of X_A'X_A = R'R (the Schur complement
// N_A' W⁻¹ N_A), updated column by column (append: one solve, delete: Givens rotations). With
// only the equalities active (the MPC's rigid link, box inactive) the QP is one Schur
// complement solve of size m = Hp: Σ_g J_g W_g⁻¹ J_g'.
#ifndef CLOTHMPC_PLUGINS_SOLVER_SQP_BLOCK_QP_H_
#define CLOTHMPC_PLUGINS_SOLVER_SQP_BLOCK_QP_H_

#include <cstdint>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>

namespace clothmpc::solver_sqp {

using Eigen::MatrixXd;
using Eigen::VectorXd;

/// A partition of the n variables into groups in which the Hessian is block-diagonal. Vectors
/// handed to BlockCholesky are "packed": group 0's variables first (in vars(0) order), then
/// group 1's, and so on.
class Partition {
 public:
  /// One group holding every variable (no structure: a dense factorisation).
  static Partition Single(int n);
  /// From the ABI's var_group (n entries, each in [0, num_groups)); empty groups are dropped.
  /// @pre every entry is in range (the caller checks and reports).
  static Partition FromGroups(const int32_t* var_group, int n, int num_groups);

  int n() const { return n_; }
  int num_groups() const { return static_cast<int>(vars_.size()); }
  const std::vector<int>& vars(int g) const { return vars_[g]; }
  int size(int g) const { return static_cast<int>(vars_[g].size()); }
  int offset(int g) const { return offset_[g]; }
  int group_of(int j) const { return group_of_[j]; }
  /// Position of variable j in the packed order.
  int packed(int j) const { return packed_[j]; }

  void Pack(const double* natural, double* packed) const;
  void Unpack(const double* packed, double* natural) const;

 private:
  void Index();
  int n_ = 0;
  std::vector<std::vector<int>> vars_;
  std::vector<int> offset_, group_of_, packed_;
};

/// W = blkdiag(L_g L_g') over a partition.
class BlockCholesky {
 public:
  void Reset(const Partition& partition);
  /// Factors block g (size(g) x size(g), symmetric). Returns false when it is not positive
  /// definite (the previous factor of that group is then invalid).
  bool FactorGroup(int g, const MatrixXd& block);
  /// The same without copying block: the factor takes its storage, and block is left holding
  /// a matrix of its size with unspecified entries. L(g)'s strict upper triangle is unspecified
  /// either way (only its lower triangle is read).
  bool FactorGroupInPlace(int g, MatrixXd& block);
  /// x <- L⁻¹ x on a packed vector.
  void SolveL(double* packed) const;
  /// x <- L⁻ᵀ x on a packed vector.
  void SolveLt(double* packed) const;
  /// x <- L⁻¹ x restricted to group g (x has size(g) entries).
  void SolveLGroup(int g, double* x) const;
  const MatrixXd& L(int g) const { return L_[g]; }
  const Partition& partition() const { return *partition_; }

 private:
  const Partition* partition_ = nullptr;
  std::vector<MatrixXd> L_;
};

/// One constraint of the QP: a bound of variable `index` or row `index` of J.
struct ActiveItem {
  enum Kind : uint8_t { kBound = 0, kRow = 1 };
  enum Side : int8_t { kLower = -1, kEquality = 0, kUpper = 1 };
  Kind kind = kBound;
  Side side = kLower;
  int index = 0;
  bool operator==(const ActiveItem& o) const {
    return kind == o.kind && side == o.side && index == o.index;
  }
};

/// The data of one QP. Every pointer is borrowed for the call to Solve.
struct QpData {
  const double* c = nullptr;         ///< gradient, n
  const double* bound_lo = nullptr;  ///< n, -inf for none (lo == hi: a fixed variable)
  const double* bound_hi = nullptr;
  int m = 0;
  const double* J = nullptr;       ///< row-major m x n
  const double* row_lo = nullptr;  ///< m, -inf for none (lo == hi: an equality)
  const double* row_hi = nullptr;
  /// Inequalities to start from (the last active set); equalities are always active.
  const std::vector<ActiveItem>* warm = nullptr;
  /// Polled at every active-set change; true abandons the solve (status kStopped).
  bool (*stop)(void* user) = nullptr;
  void* stop_user = nullptr;
};

/// Goldfarb-Idnani dual active-set QP over a BlockCholesky (see the file comment).
class DualActiveSetQp {
 public:
  enum class Status { kOptimal, kInfeasible, kIterationLimit, kStopped };

  /// Solves the QP with W = L L' of `chol`. The solution, the multipliers and the active set
  /// stay available until the next Solve.
  Status Solve(const BlockCholesky& chol, const QpData& data);

  /// The step d (natural order, n).
  const VectorXd& d() const { return d_; }
  /// Multipliers of the rows in the convention L = f + λ'g: λ_i >= 0 at an active upper side,
  /// <= 0 at a lower side, free for an equality, 0 for an inactive row.
  void RowMultipliers(double* lambda) const;
  /// The active constraints in order (equalities and inequalities).
  const std::vector<ActiveItem>& active() const { return items_; }
  /// The active inequalities (what the next solve warm-starts from).
  std::vector<ActiveItem> ActiveInequalities() const;
  /// Active-set changes (constraint additions and deletions) of the last solve.
  int changes() const { return changes_; }
  /// d'W d of the step (= ||v||² in the transformed variables).
  double Curvature() const { return v_.squaredNorm(); }

  /// The least-W-norm dd with n_k'dd = target_k for every active constraint k (targets in
  /// the order of active(), as values of the constraint function: the bound or the row side
  /// minus its value at the new point). Used for the second-order correction.
  void Correction(const std::vector<double>& target, VectorXd& dd);

 private:
  // Normal of item k in packed transformed space: x = L⁻¹ n (sign included); returns the
  // first index of its non-zero range (a bound is zero before its position).
  int Transform(const ActiveItem& item, double* x);
  double Sign(const ActiveItem& item) const { return item.side == ActiveItem::kUpper ? -1.0 : 1.0; }
  // b of item in the >= form n'd >= b.
  double Rhs(const ActiveItem& item) const;
  void EnsureCapacity(int q);
  // The steps of Solve: the buffers for a problem of this size; the rows sorted into equalities
  // (returned) and inequalities; the working set of the equalities, the fixed variables and the
  // warm start; a dual-feasible start; the most violated inactive constraint.
  void StartBuffers(const BlockCholesky& chol, const QpData& data);
  const std::vector<int>& SortRows(const QpData& data);
  void AddEqualities(const BlockCholesky& chol, const QpData& data, const std::vector<int>& equalities);
  void AddWarmStart(const QpData& data);
  void DropNegativeMultipliers();
  bool MostViolated(const QpData& data, ActiveItem* item) const;
  // Appends with the R column already computed: a = R⁻ᵀ X'x, rho = ||x - X R⁻¹ a||.
  void Append(const ActiveItem& item, const double* x, const double* a, double rho, double u);
  // Appends if independent of the active set (warm start); returns false when dependent.
  bool AppendIfIndependent(const ActiveItem& item);
  void Delete(int k);
  // The EQP on the current active set: u = S⁻¹(b - X'vu), v = vu + X u.
  void SolveActive();
  void ComputeD();
  // Adds item (violated) by a Goldfarb-Idnani step; false when the QP is infeasible.
  bool Add(const ActiveItem& item, int* guard);
  bool Stop() const { return data_.stop != nullptr && data_.stop(data_.stop_user); }
  void MarkActive(const ActiveItem& item, bool active);
  bool IsActive(const ActiveItem& item) const;

  const BlockCholesky* chol_ = nullptr;
  QpData data_;
  int n_ = 0, q_ = 0, changes_ = 0;
  std::vector<ActiveItem> items_;
  std::vector<double> b_;  // rhs per active item (>= form)
  MatrixXd X_;             // n x capacity: active transformed normals (packed)
  MatrixXd R_;             // capacity x capacity: X_A'X_A = R'R, upper triangular
  VectorXd u_;             // multipliers per active item (>= form, >= 0 for inequalities)
  VectorXd vu_, v_, d_packed_, d_;
  VectorXd x_, z_, s_, a_, r_;  // work
  std::vector<int8_t> bound_active_, row_active_;
  std::vector<int> ineq_rows_;
  std::vector<double> row_scale_;  // ||J_i||_1 (inequality rows)
  std::vector<int> eq_rows_;       // the equality rows (SortRows)
  MatrixXd schur_;                 // X_E'X_E of the equalities (AddEqualities)
  Eigen::LLT<MatrixXd, Eigen::Lower> schur_llt_;
  VectorXd rhs_;                   // SolveActive's right-hand side
};

}  // namespace clothmpc::solver_sqp

#endif  // CLOTHMPC_PLUGINS_SOLVER_SQP_BLOCK_QP_H_
