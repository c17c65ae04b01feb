#include "block_qp.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Cholesky>

namespace clothmpc::solver_sqp {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// A constraint whose transformed normal keeps less than this fraction of its squared length
// after projection onto the active normals (an angle below 1e-6 rad) counts as dependent.
constexpr double kDependent = 1e-12;
// Violations below kFeasible * max(1, |bound|, rounding scale) are not acted on: they are
// rounding, and chasing them could cycle.
constexpr double kFeasible = 1e-12;

}  // namespace

// ---------------------------------------------------------------------------------------------
// Partition
// ---------------------------------------------------------------------------------------------

Partition Partition::Single(int n) {
  Partition p;
  p.n_ = n;
  p.vars_.assign(1, std::vector<int>(n));
  for (int j = 0; j < n; ++j) p.vars_[0][j] = j;
  p.Index();
  return p;
}

Partition Partition::FromGroups(const int32_t* var_group, int n, int num_groups) {
  Partition p;
  p.n_ = n;
  std::vector<std::vector<int>> all(static_cast<size_t>(num_groups));
  for (int j = 0; j < n; ++j) all[static_cast<size_t>(var_group[j])].push_back(j);
  for (std::vector<int>& g : all) {
    if (!g.empty()) p.vars_.push_back(std::move(g));
  }
  p.Index();
  return p;
}

void Partition::Index() {
  offset_.assign(vars_.size(), 0);
  group_of_.assign(static_cast<size_t>(n_), 0);
  packed_.assign(static_cast<size_t>(n_), 0);
  int at = 0;
  for (size_t g = 0; g < vars_.size(); ++g) {
    offset_[g] = at;
    for (int j : vars_[g]) {
      group_of_[static_cast<size_t>(j)] = static_cast<int>(g);
      packed_[static_cast<size_t>(j)] = at++;
    }
  }
}

void Partition::Pack(const double* natural, double* packed) const {
  for (int j = 0; j < n_; ++j) packed[packed_[static_cast<size_t>(j)]] = natural[j];
}

void Partition::Unpack(const double* packed, double* natural) const {
  for (int j = 0; j < n_; ++j) natural[j] = packed[packed_[static_cast<size_t>(j)]];
}

// ---------------------------------------------------------------------------------------------
// BlockCholesky
// ---------------------------------------------------------------------------------------------

void BlockCholesky::Reset(const Partition& partition) {
  partition_ = &partition;
  L_.resize(static_cast<size_t>(partition.num_groups()));
}

namespace {

// L <- its Cholesky factor in place (lower triangle; the strict upper triangle is left as it
// was: every solve reads the factor through triangularView<Lower>). max_diag: the largest
// |diagonal entry| of the matrix factored.
bool FactorInPlace(MatrixXd& L, double max_diag) {
  Eigen::LLT<Eigen::Ref<MatrixXd>, Eigen::Lower> llt(L);  // in place, lower triangle
  if (llt.info() != Eigen::Success) return false;
  // LLT succeeds on matrices that are positive definite only up to rounding; a pivot that
  // lost all but 1e-13 of its diagonal is treated as not positive definite.
  for (int i = 0; i < L.rows(); ++i) {
    if (!(L(i, i) * L(i, i) > 1e-13 * max_diag)) return false;
  }
  return true;
}

double MaxAbsDiagonal(const MatrixXd& block) {
  double max_diag = 0.0;
  for (int i = 0; i < block.rows(); ++i) max_diag = std::max(max_diag, std::abs(block(i, i)));
  return max_diag;
}

}  // namespace

bool BlockCholesky::FactorGroup(int g, const MatrixXd& block) {
  MatrixXd& L = L_[static_cast<size_t>(g)];
  L = block;
  return FactorInPlace(L, MaxAbsDiagonal(block));
}

bool BlockCholesky::FactorGroupInPlace(int g, MatrixXd& block) {
  const double max_diag = MaxAbsDiagonal(block);
  MatrixXd& L = L_[static_cast<size_t>(g)];
  L.swap(block);  // the factor takes block's storage: no copy
  return FactorInPlace(L, max_diag);
}

void BlockCholesky::SolveLGroup(int g, double* x) const {
  const MatrixXd& L = L_[static_cast<size_t>(g)];
  Eigen::Map<VectorXd> seg(x, L.rows());
  L.triangularView<Eigen::Lower>().solveInPlace(seg);
}

void BlockCholesky::SolveL(double* packed) const {
  for (int g = 0; g < partition_->num_groups(); ++g) SolveLGroup(g, packed + partition_->offset(g));
}

void BlockCholesky::SolveLt(double* packed) const {
  for (int g = 0; g < partition_->num_groups(); ++g) {
    const MatrixXd& L = L_[static_cast<size_t>(g)];
    Eigen::Map<VectorXd> seg(packed + partition_->offset(g), L.rows());
    L.triangularView<Eigen::Lower>().transpose().solveInPlace(seg);
  }
}

// ---------------------------------------------------------------------------------------------
// DualActiveSetQp
// ---------------------------------------------------------------------------------------------

double DualActiveSetQp::Rhs(const ActiveItem& item) const {
  const int i = item.index;
  if (item.kind == ActiveItem::kBound) {
    return item.side == ActiveItem::kUpper ? -data_.bound_hi[i] : data_.bound_lo[i];
  }
  return item.side == ActiveItem::kUpper ? -data_.row_hi[i] : data_.row_lo[i];
}

int DualActiveSetQp::Transform(const ActiveItem& item, double* x) {
  const Partition& p = chol_->partition();
  Eigen::Map<VectorXd> out(x, n_);
  if (item.kind == ActiveItem::kBound) {
    // L⁻¹ e_j is zero before position j within its group and outside the group.
    out.setZero();
    const int g = p.group_of(item.index);
    const int pos = p.packed(item.index);
    const int local = pos - p.offset(g);
    const int len = p.size(g) - local;
    out[pos] = Sign(item);
    chol_->L(g).bottomRightCorner(len, len).triangularView<Eigen::Lower>().solveInPlace(
        out.segment(pos, len));
    return pos;
  }
  const double sign = Sign(item);
  const double* row = data_.J + static_cast<size_t>(item.index) * n_;
  for (int j = 0; j < n_; ++j) x[p.packed(j)] = sign * row[j];
  chol_->SolveL(x);
  return 0;
}

void DualActiveSetQp::EnsureCapacity(int q) {
  if (q <= X_.cols()) return;
  const int cap = std::max<int>(q, std::max<int>(8, 2 * static_cast<int>(X_.cols())));
  const int old = static_cast<int>(X_.cols());
  X_.conservativeResize(n_, cap);
  R_.conservativeResize(cap, cap);
  u_.conservativeResize(cap);
  // Keep R exactly upper triangular outside its active block.
  R_.rightCols(cap - old).setZero();
  R_.bottomRows(cap - old).setZero();
}

void DualActiveSetQp::MarkActive(const ActiveItem& item, bool active) {
  const int8_t code =
      active ? static_cast<int8_t>(item.side == ActiveItem::kEquality ? 2 : item.side) : 0;
  if (item.kind == ActiveItem::kBound) {
    bound_active_[static_cast<size_t>(item.index)] = code;
  } else {
    row_active_[static_cast<size_t>(item.index)] = code;
  }
}

bool DualActiveSetQp::IsActive(const ActiveItem& item) const {
  return item.kind == ActiveItem::kBound ? bound_active_[static_cast<size_t>(item.index)] != 0
                                         : row_active_[static_cast<size_t>(item.index)] != 0;
}

void DualActiveSetQp::Append(const ActiveItem& item, const double* x, const double* a, double rho,
                             double u) {
  EnsureCapacity(q_ + 1);
  X_.col(q_) = Eigen::Map<const VectorXd>(x, n_);
  R_.col(q_).head(q_) = Eigen::Map<const VectorXd>(a, q_);
  R_(q_, q_) = rho;
  // Below the diagonal R is exactly zero (the Givens rotations of Delete rely on it), whatever
  // an earlier solve left in the buffer.
  R_.row(q_).head(q_).setZero();
  R_.col(q_).tail(R_.rows() - q_ - 1).setZero();
  u_(q_) = u;
  items_.push_back(item);
  b_.push_back(Rhs(item));
  MarkActive(item, true);
  ++q_;
}

bool DualActiveSetQp::AppendIfIndependent(const ActiveItem& item) {
  const int lo = Transform(item, x_.data());
  const int len = n_ - lo;
  const double xx = x_.segment(lo, len).squaredNorm();
  if (!(xx > 0.0)) return false;
  s_.resize(q_);
  a_.resize(q_);
  r_.resize(q_);
  if (q_ > 0) {
    s_.noalias() = X_.block(lo, 0, len, q_).transpose() * x_.segment(lo, len);
    const auto R = R_.topLeftCorner(q_, q_).triangularView<Eigen::Upper>();
    a_ = R.transpose().solve(s_);
    r_ = R.solve(a_);
    z_ = x_;
    z_.noalias() -= X_.leftCols(q_) * r_;
  } else {
    z_ = x_;
  }
  const double zz = z_.squaredNorm();
  if (!(zz > kDependent * xx)) return false;
  Append(item, x_.data(), a_.data(), std::sqrt(zz), 0.0);
  return true;
}

void DualActiveSetQp::Delete(int k) {
  const ActiveItem removed = items_[static_cast<size_t>(k)];
  for (int j = k; j + 1 < q_; ++j) {
    X_.col(j) = X_.col(j + 1);
    R_.col(j).head(q_) = R_.col(j + 1).head(q_);
    u_(j) = u_(j + 1);
  }
  items_.erase(items_.begin() + k);
  b_.erase(b_.begin() + k);
  // R is now upper Hessenberg from column k on: Givens rotations on rows (j, j+1) restore the
  // triangle. Rotating rows keeps R'R = X_A'X_A.
  const int cols = q_ - 1;
  for (int j = k; j < cols; ++j) {
    const double a = R_(j, j), b = R_(j + 1, j);
    if (b == 0.0) continue;
    const double h = std::hypot(a, b);
    const double c = a / h, s = b / h;
    for (int col = j; col < cols; ++col) {
      const double t1 = R_(j, col), t2 = R_(j + 1, col);
      R_(j, col) = c * t1 + s * t2;
      R_(j + 1, col) = -s * t1 + c * t2;
    }
    R_(j + 1, j) = 0.0;
  }
  --q_;
  R_.row(q_).head(q_ + 1).setZero();
  R_.col(q_).head(q_ + 1).setZero();
  MarkActive(removed, false);
  ++changes_;
}

void DualActiveSetQp::SolveActive() {
  v_ = vu_;
  if (q_ == 0) return;
  VectorXd& rhs = rhs_;
  rhs.resize(q_);
  for (int k = 0; k < q_; ++k) rhs(k) = b_[static_cast<size_t>(k)];
  rhs.noalias() -= X_.leftCols(q_).transpose() * vu_;
  const auto R = R_.topLeftCorner(q_, q_).triangularView<Eigen::Upper>();
  R.transpose().solveInPlace(rhs);
  R.solveInPlace(rhs);
  u_.head(q_) = rhs;
  v_.noalias() += X_.leftCols(q_) * rhs;
}

void DualActiveSetQp::ComputeD() {
  d_packed_ = v_;
  chol_->SolveLt(d_packed_.data());
  chol_->partition().Unpack(d_packed_.data(), d_.data());
}

bool DualActiveSetQp::Add(const ActiveItem& p, int* guard) {
  const int lo = Transform(p, x_.data());
  const int len = n_ - lo;
  const double bp = Rhs(p);
  const double xx = x_.segment(lo, len).squaredNorm();
  double up = 0.0;
  for (;;) {
    ++*guard;
    s_.resize(q_);
    a_.resize(q_);
    r_.resize(q_);
    z_ = x_;
    if (q_ > 0) {
      s_.noalias() = X_.block(lo, 0, len, q_).transpose() * x_.segment(lo, len);
      const auto R = R_.topLeftCorner(q_, q_).triangularView<Eigen::Upper>();
      a_ = R.transpose().solve(s_);
      r_ = R.solve(a_);
      z_.noalias() -= X_.leftCols(q_) * r_;
    }
    const double zz = z_.squaredNorm();
    double t1 = kInf;
    int drop = -1;
    for (int k = 0; k < q_; ++k) {
      if (items_[static_cast<size_t>(k)].side == ActiveItem::kEquality || !(r_(k) > 0.0)) continue;
      const double ratio = u_(k) / r_(k);
      if (ratio < t1) {
        t1 = ratio;
        drop = k;
      }
    }
    const double violation = bp - x_.segment(lo, len).dot(v_.segment(lo, len));
    if (!(violation > 0.0)) {
      // Satisfied through the partial steps (rounding): restore the exact EQP point.
      if (up != 0.0) SolveActive();
      return true;
    }
    const bool dependent = !(zz > kDependent * xx);
    const double t2 = dependent ? kInf : violation / zz;
    const double t = std::min(t1, t2);
    if (!std::isfinite(t)) return false;  // no multiplier can absorb it: infeasible
    if (!dependent) v_.noalias() += t * z_;
    if (q_ > 0) u_.head(q_).noalias() -= t * r_;
    up += t;
    ++changes_;
    if (t2 <= t1) {
      Append(p, x_.data(), a_.data(), std::sqrt(zz), up);
      return true;
    }
    u_(drop) = 0.0;
    Delete(drop);
  }
}

void DualActiveSetQp::StartBuffers(const BlockCholesky& chol, const QpData& data) {
  chol_ = &chol;
  data_ = data;
  n_ = chol.partition().n();
  const int m = data.m;
  q_ = 0;
  changes_ = 0;
  items_.clear();
  b_.clear();
  vu_.resize(n_);
  v_.resize(n_);
  d_packed_.resize(n_);
  d_.resize(n_);
  x_.resize(n_);
  z_.resize(n_);
  bound_active_.assign(static_cast<size_t>(n_), 0);
  row_active_.assign(static_cast<size_t>(m), 0);
  if (X_.rows() != n_) {
    X_.resize(n_, 0);
    R_.resize(0, 0);
    u_.resize(0);
  }
}

// Rows: equalities are always active; inequalities are checked and added as needed.
const std::vector<int>& DualActiveSetQp::SortRows(const QpData& data) {
  const int m = data.m;
  std::vector<int>& equalities = eq_rows_;
  equalities.clear();
  ineq_rows_.clear();
  row_scale_.assign(static_cast<size_t>(m), 0.0);
  for (int i = 0; i < m; ++i) {
    const double lo = data.row_lo[i], hi = data.row_hi[i];
    if (lo == hi) {
      equalities.push_back(i);
    } else if (lo > -kInf || hi < kInf) {
      ineq_rows_.push_back(i);
      const Eigen::Map<const VectorXd> row(data.J + static_cast<size_t>(i) * n_, n_);
      row_scale_[static_cast<size_t>(i)] = row.lpNorm<1>();
    }
  }
  return equalities;
}

// Equalities in bulk: X_E = L⁻¹ J_E' group by group, R from the Cholesky factor of the Schur
// complement X_E'X_E = Σ_g J_{E,g} W_g⁻¹ J_{E,g}' (size m_E).
void DualActiveSetQp::AddEqualities(const BlockCholesky& chol, const QpData& data, const std::vector<int>& equalities) {
  const Partition& part = chol.partition();
  const int me = static_cast<int>(equalities.size());
  if (me == 0) return;
  EnsureCapacity(me);
  for (int g = 0; g < part.num_groups(); ++g) {
    const std::vector<int>& vars = part.vars(g);
    auto block = X_.block(part.offset(g), 0, part.size(g), me);
    for (int e = 0; e < me; ++e) {
      const double* row = data.J + static_cast<size_t>(equalities[static_cast<size_t>(e)]) * n_;
      for (int k = 0; k < part.size(g); ++k) block(k, e) = row[vars[static_cast<size_t>(k)]];
    }
    chol.L(g).triangularView<Eigen::Lower>().solveInPlace(block);
  }
  // S and its factor keep their storage across solves (the same arithmetic as fresh ones).
  MatrixXd& S = schur_;
  S.setZero(me, me);
  S.selfadjointView<Eigen::Lower>().rankUpdate(X_.leftCols(me).transpose());
  Eigen::LLT<MatrixXd, Eigen::Lower>& llt = schur_llt_;
  llt.compute(S);
  bool bulk_ok = llt.info() == Eigen::Success;
  if (bulk_ok) {
    const MatrixXd& L = llt.matrixLLT();
    for (int e = 0; e < me; ++e) {
      if (!(L(e, e) * L(e, e) > kDependent * S(e, e))) bulk_ok = false;
    }
  }
  if (bulk_ok) {
    R_.leftCols(me).setZero();
    R_.topLeftCorner(me, me) = llt.matrixU();
    for (int e = 0; e < me; ++e) {
      const ActiveItem item{ActiveItem::kRow, ActiveItem::kEquality, equalities[static_cast<size_t>(e)]};
      items_.push_back(item);
      b_.push_back(Rhs(item));
      MarkActive(item, true);
      u_(e) = 0.0;
    }
    q_ = me;
  } else {
    // Dependent equalities: one by one, the dependent ones are left out (redundant when
    // consistent; the SQP's merit function deals with an inconsistent linearisation).
    R_.setZero();
    for (int i : equalities) AppendIfIndependent({ActiveItem::kRow, ActiveItem::kEquality, i});
  }
}

// Warm start: the last active inequalities, where they still make sense.
void DualActiveSetQp::AddWarmStart(const QpData& data) {
  if (data.warm == nullptr) return;
  const int m = data.m;
  for (const ActiveItem& item : *data.warm) {
    if (item.side == ActiveItem::kEquality) continue;
    if (item.kind == ActiveItem::kBound) {
      if (item.index < 0 || item.index >= n_) continue;
      const double lo = data.bound_lo[item.index], hi = data.bound_hi[item.index];
      if (lo == hi || (item.side == ActiveItem::kLower ? lo : hi) ==
                          (item.side == ActiveItem::kLower ? -kInf : kInf))
        continue;
    } else {
      if (item.index < 0 || item.index >= m) continue;
      const double lo = data.row_lo[item.index], hi = data.row_hi[item.index];
      if (lo == hi || (item.side == ActiveItem::kLower ? lo : hi) ==
                          (item.side == ActiveItem::kLower ? -kInf : kInf))
        continue;
    }
    if (IsActive(item)) continue;
    AppendIfIndependent(item);
  }
}

// A dual-feasible start: the EQP on the working set, dropping inequalities whose multipliers
// come out negative until none does.
void DualActiveSetQp::DropNegativeMultipliers() {
  SolveActive();
  for (;;) {
    int worst = -1;
    double most = 0.0;
    for (int k = 0; k < q_; ++k) {
      if (items_[static_cast<size_t>(k)].side != ActiveItem::kEquality && u_(k) < most) {
        most = u_(k);
        worst = k;
      }
    }
    if (worst < 0) break;
    Delete(worst);
    SolveActive();
  }
}

// The most violated inactive bound or inequality row at the current step d (false: none).
bool DualActiveSetQp::MostViolated(const QpData& data, ActiveItem* item) const {
  const double d_max = d_.lpNorm<Eigen::Infinity>();
  double worst = 0.0;
  bool found = false;
  for (int j = 0; j < n_; ++j) {
    if (bound_active_[static_cast<size_t>(j)] != 0) continue;
    const double lo = data.bound_lo[j], hi = data.bound_hi[j];
    if (lo == hi) continue;
    const double dj = d_[j];
    if (lo - dj > kFeasible * std::max(1.0, std::abs(lo)) && lo - dj > worst) {
      worst = lo - dj;
      *item = {ActiveItem::kBound, ActiveItem::kLower, j};
      found = true;
    }
    if (dj - hi > kFeasible * std::max(1.0, std::abs(hi)) && dj - hi > worst) {
      worst = dj - hi;
      *item = {ActiveItem::kBound, ActiveItem::kUpper, j};
      found = true;
    }
  }
  for (int i : ineq_rows_) {
    if (row_active_[static_cast<size_t>(i)] != 0) continue;
    const Eigen::Map<const VectorXd> row(data.J + static_cast<size_t>(i) * n_, n_);
    const double jd = row.dot(d_);
    const double lo = data.row_lo[i], hi = data.row_hi[i];
    const double scale = row_scale_[static_cast<size_t>(i)];
    if (!(scale > 0.0)) continue;  // a zero row: nothing a step can change
    const double round = scale * d_max;
    // Ranked by the distance to the row's hyperplane in the d metric of the 1-norm.
    if (lo > -kInf && lo - jd > kFeasible * std::max({1.0, std::abs(lo), round}) && (lo - jd) / scale > worst) {
      worst = (lo - jd) / scale;
      *item = {ActiveItem::kRow, ActiveItem::kLower, i};
      found = true;
    }
    if (hi < kInf && jd - hi > kFeasible * std::max({1.0, std::abs(hi), round}) && (jd - hi) / scale > worst) {
      worst = (jd - hi) / scale;
      *item = {ActiveItem::kRow, ActiveItem::kUpper, i};
      found = true;
    }
  }
  return found;
}

DualActiveSetQp::Status DualActiveSetQp::Solve(const BlockCholesky& chol, const QpData& data) {
  StartBuffers(chol, data);
  // The unconstrained minimiser in v: v = -L⁻¹c.
  chol.partition().Pack(data.c, vu_.data());
  chol.SolveL(vu_.data());
  vu_ = -vu_;
  AddEqualities(chol, data, SortRows(data));
  // Fixed variables are equalities too.
  for (int j = 0; j < n_; ++j) {
    if (data.bound_lo[j] == data.bound_hi[j]) {
      AppendIfIndependent({ActiveItem::kBound, ActiveItem::kEquality, j});
    }
  }
  AddWarmStart(data);
  DropNegativeMultipliers();

  // Goldfarb-Idnani: add the most violated constraint until none is.
  const int limit = 5 * (n_ + data.m) + 50;
  int guard = 0;
  // v is the exact EQP point of the working set: DropNegativeMultipliers ends with SolveActive,
  // so the clean re-solve below would repeat it on identical inputs (the common MPC case: the
  // link's equalities alone, no bound violated, is then one Schur solve, not two).
  bool cleaned = true;
  for (;;) {
    if (Stop()) return Status::kStopped;
    if (guard > limit) return Status::kIterationLimit;
    ComputeD();
    ActiveItem worst_item;
    if (!MostViolated(data, &worst_item)) {
      if (cleaned) break;
      // The incremental updates carry rounding: re-solve the final working set exactly once
      // and check again.
      SolveActive();
      cleaned = true;
      continue;
    }
    cleaned = false;
    if (!Add(worst_item, &guard)) return Status::kInfeasible;
  }
  return Status::kOptimal;
}

void DualActiveSetQp::RowMultipliers(double* lambda) const {
  std::fill(lambda, lambda + data_.m, 0.0);
  for (int k = 0; k < q_; ++k) {
    const ActiveItem& item = items_[static_cast<size_t>(k)];
    if (item.kind == ActiveItem::kRow) lambda[item.index] = -Sign(item) * u_(k);
  }
}

std::vector<ActiveItem> DualActiveSetQp::ActiveInequalities() const {
  std::vector<ActiveItem> out;
  for (const ActiveItem& item : items_) {
    if (item.side != ActiveItem::kEquality) out.push_back(item);
  }
  return out;
}

void DualActiveSetQp::Correction(const std::vector<double>& target, VectorXd& dd) {
  VectorXd packed = VectorXd::Zero(n_);
  if (q_ > 0) {
    VectorXd y(q_);
    for (int k = 0; k < q_; ++k)
      y(k) = Sign(items_[static_cast<size_t>(k)]) * target[static_cast<size_t>(k)];
    const auto R = R_.topLeftCorner(q_, q_).triangularView<Eigen::Upper>();
    R.transpose().solveInPlace(y);
    R.solveInPlace(y);
    packed.noalias() = X_.leftCols(q_) * y;
    chol_->SolveLt(packed.data());
  }
  dd.resize(n_);
  chol_->partition().Unpack(packed.data(), dd.data());
}

}  // namespace clothmpc::solver_sqp
