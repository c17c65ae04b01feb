// A dense-band LDLᵀ factorisation for the FEM projection's J M⁻¹ Jᵀ (symmetric, banded once
// the constraints are ordered along the mesh). For these matrices (bandwidth ~6n, 3n² rows)
// it does a fifth of the work of Eigen's simplicial LDLT, which treats the band as general
// sparse. No pivoting: D may hold negative or tiny entries, as SimplicialLDLT allows.
//
// Row i of L solves L(lo, lo) w = A(i, lo..) by forward substitution (w(k) = L(i, k) D(k),
// lo = i - bandwidth): one dot product of w with an earlier row of L per entry, its terms
// added in the order of Eigen's vectorised dot with SSE2 (four interleaved partial sums,
// then the remainder; band_ldlt.cc). The factor is that row-at-a-time factorisation, bit
// for bit, computed faster in ways that keep every sum (docs/models.md, the FEM's speed):
//
// - the envelope: L is zero left of A's first non-zero of each row (LDLᵀ makes no fill
//   there), so those entries are not computed, and each dot product skips its leading zero
//   terms in multiples of 4 counted from the same start: every remaining term lands in the
//   same partial sum and the remainder is the same. A skipped term is w(k) L(j, k) with
//   w(k) = ±0 and a finite L(j, k), an exact ±0, which leaves unchanged every partial sum
//   it would have been added to, unless all of that sum's terms are zero: then at most the
//   sign of that zero differs, and a zero's sign changes no sum, product or quotient it
//   enters except in sign again (x + ±0 = x for x ≠ 0, x (±0) and ±0 / x are ±0; it is
//   never a divisor: Factorise fails on a zero pivot). So for any finite factor every
//   non-zero entry, every pivot and every solution is the row-at-a-time one;
// - blocks of 4 W rows for vectors of W lanes (8 with SSE2, 16 with AVX): each earlier row
//   of L is loaded once for two vectors' rows, the rows i + p, i + p + 4, ... in the lanes
//   of one vector, so that the lanes start their dot products at the same column modulo 4,
//   keep the same four partial sums and the same remainder (band_ldlt_blocks.h).
#ifndef CLOTHMPC_MODEL_FEM_SOM_BAND_LDLT_H_
#define CLOTHMPC_MODEL_FEM_SOM_BAND_LDLT_H_

#include <vector>

#include <Eigen/Core>

namespace clothmpc::fem_som {

class BandLdlt {
 public:
  /// The vector instructions of the block kernel; every choice gives the same factor.
  enum class Vectors { kSse2, kAvx };
  /// AVX when this build has the AVX kernel and the CPU (and OS) support it, else SSE2.
  static Vectors Widest();

  /// An m x m symmetric matrix whose entries (i, j) vanish for |i - j| > bandwidth.
  void Resize(int m, int bandwidth);
  int size() const { return m_; }
  int bandwidth() const { return b_; }

  /// Storage index of entry (i, j), j <= i <= j + bandwidth (the lower band, row-wise).
  int Index(int i, int j) const { return i * (b_ + 1) + (j - i + b_); }
  double* values() { return band_.data(); }
  const double* values() const { return band_.data(); }
  size_t num_values() const { return band_.size(); }
  /// D after Factorise (a factorisation written elsewhere, e.g. a test's reference, fills
  /// values() with L and this with D before Solve).
  double* pivots() { return d_.data(); }
  const double* pivots() const { return d_.data(); }

  /// Factorises the matrix held in values() in place. Returns false on a zero pivot.
  /// Entries left of a row's first non-zero keep their (zero) value.
  bool Factorise() { return Factorise(Widest()); }
  bool Factorise(Vectors vectors);

  /// Solves (L D Lᵀ) x = rhs in place.
  void Solve(Eigen::VectorXd& x) const;

 private:
  bool FactoriseRowFrom(int row, int j_begin, double* wr);
  bool SamePhaseInEveryVector(int i, int block) const;
  int Low(int row) const { return row > b_ ? row - b_ : 0; }
  // The first column of row's dot products: its band start plus the whole multiples of 4
  // of zeros left of its envelope.
  int DotStart(int row) const { return Low(row) + 4 * ((envelope_[row] - Low(row)) / 4); }
  double* Row(int i) { return &band_[static_cast<size_t>(i) * (b_ + 1)]; }
  const double* Row(int i) const { return &band_[static_cast<size_t>(i) * (b_ + 1)]; }
  void ForwardSubstitution(double* x) const;  // L y = x
  void BackSubstitution(double* x) const;     // Lᵀ x = y

  int m_ = 0, b_ = 0;
  std::vector<double> band_, d_, w_, l_, row_w_;  // w_, l_, row_w_: the blocks' scratch
  std::vector<int> envelope_;  // column of each row's first non-zero (its diagonal if none)
};

}  // namespace clothmpc::fem_som

#endif  // CLOTHMPC_MODEL_FEM_SOM_BAND_LDLT_H_
