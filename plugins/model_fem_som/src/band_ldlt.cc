#include "band_ldlt.h"

#include <algorithm>
#include <cstdint>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "band_ldlt_blocks.h"

namespace clothmpc::fem_som {

namespace band_ldlt_blocks {
// band_ldlt_avx.cc: whether this build has FactoriseBlock with AVX vectors (16 rows), and it.
bool AvxKernelBuilt();
bool FactoriseBlockAvx(const BandView& v, int i);
}  // namespace band_ldlt_blocks

namespace {

using band_ldlt_blocks::BandView;
using band_ldlt_blocks::FactoriseBlock;

#if defined(__SSE2__)
struct Sse2 {
  static constexpr int kLanes = 2;
  using T = __m128d;
  static T Load(const double* p) { return _mm_load_pd(p); }  // p 16-byte aligned
  static void Store(double* out, T a) { _mm_store_pd(out, a); }
  static T Splat(double v) { return _mm_set1_pd(v); }
  static T Zero() { return _mm_setzero_pd(); }
  static T Add(T a, T b) { return _mm_add_pd(a, b); }
  static T Sub(T a, T b) { return _mm_sub_pd(a, b); }
  static T Mul(T a, T b) { return _mm_mul_pd(a, b); }
  static T Div(T a, T b) { return _mm_div_pd(a, b); }
};
#else
struct Sse2 {  // the same arithmetic on pairs of doubles
  static constexpr int kLanes = 2;
  struct T {
    double v[2];
  };
  static T Load(const double* p) { return {{p[0], p[1]}}; }
  static void Store(double* out, T a) { std::copy(a.v, a.v + 2, out); }
  static T Splat(double v) { return {{v, v}}; }
  static T Zero() { return {{0.0, 0.0}}; }
  static T Add(T a, T b) { return {{a.v[0] + b.v[0], a.v[1] + b.v[1]}}; }
  static T Sub(T a, T b) { return {{a.v[0] - b.v[0], a.v[1] - b.v[1]}}; }
  static T Mul(T a, T b) { return {{a.v[0] * b.v[0], a.v[1] * b.v[1]}}; }
  static T Div(T a, T b) { return {{a.v[0] / b.v[0], a.v[1] / b.v[1]}}; }
};
#endif

constexpr int kWidestBlock = 16;  // rows of the AVX kernel's block

// Eigen's packet math vectorises the reduction (a plain loop would need -ffast-math). For
// a dot product of length n with SSE2 it adds term k to partial sum k mod 4 for the first
// 4 ⌊n/4⌋ terms, then ((s0 + s2) + t0) + ((s1 + s3) + t1) with the next pair t0, t1 when
// n mod 4 >= 2, then the odd last term (Eigen/src/Core/Redux.h, LinearVectorizedTraversal):
// the block kernel reproduces that order.
double Dot(const double* a, const double* b, int length) {
  return Eigen::Map<const Eigen::VectorXd>(a, length).dot(Eigen::Map<const Eigen::VectorXd>(b, length));
}

double* Aligned32(std::vector<double>& v) {
  const auto address = reinterpret_cast<std::uintptr_t>(v.data());
  return v.data() + ((32 - address % 32) % 32) / sizeof(double);
}

// x(k) - L0(k) x0 - L1(k) x1 - L2(k) x2 - L3(k) x3 in this order, for k < length.
void FourUpdates(double* __restrict x, const double* __restrict L0, const double* __restrict L1,
                 const double* __restrict L2, const double* __restrict L3, int length, double x0, double x1,
                 double x2, double x3) {
  for (int k = 0; k < length; ++k) x[k] = (((x[k] - L0[k] * x0) - L1[k] * x1) - L2[k] * x2) - L3[k] * x3;
}

}  // namespace

BandLdlt::Vectors BandLdlt::Widest() {
#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
  static const Vectors widest =
      band_ldlt_blocks::AvxKernelBuilt() && __builtin_cpu_supports("avx") ? Vectors::kAvx : Vectors::kSse2;
  return widest;
#else
  return Vectors::kSse2;
#endif
}

void BandLdlt::Resize(int m, int bandwidth) {
  m_ = m;
  b_ = bandwidth;
  band_.assign(static_cast<size_t>(m) * (b_ + 1), 0.0);
  d_.assign(m, 0.0);
  envelope_.assign(m, 0);
  w_.assign(static_cast<size_t>(b_ + 2 * kWidestBlock) * kWidestBlock + 4, 0.0);
  l_.assign(w_.size(), 0.0);
  row_w_.assign(b_ + 2 * kWidestBlock, 0.0);
}

bool BandLdlt::Factorise(Vectors vectors) {
  for (int i = 0; i < m_; ++i) {
    const double* Ai = Row(i);
    int first = Low(i);
    while (first < i && Ai[first - i + b_] == 0.0) ++first;
    envelope_[i] = first;
  }
  const bool avx = vectors == Vectors::kAvx && Widest() == Vectors::kAvx;
  const BandView view{band_.data(), d_.data(), envelope_.data(), Aligned32(w_), Aligned32(l_), row_w_.data(), m_, b_};
  // The widest block whose vectors' rows start at the same column modulo 4; one row alone
  // where none does (a few rows where the band leaves column 0). The last block may reach
  // past the matrix: its rows there are the identity's, which no row of the matrix reads
  // (the rows of a lane depend only on the rows above), so the last rows, too, are solved
  // in a block, with AVX where more than an SSE2 block of them is left.
  constexpr int kSse2Block = 4 * Sse2::kLanes;
  for (int i = 0; i < m_;) {
    bool ok;
    if (avx && m_ - i > kSse2Block && SamePhaseInEveryVector(i, kWidestBlock)) {
      ok = band_ldlt_blocks::FactoriseBlockAvx(view, i);
      i += kWidestBlock;
    } else if (SamePhaseInEveryVector(i, kSse2Block)) {
      ok = FactoriseBlock<Sse2>(view, i);
      i += kSse2Block;
    } else {
      std::fill(row_w_.begin(), row_w_.end(), 0.0);
      ok = FactoriseRowFrom(i, 0, row_w_.data());
      i += 1;
    }
    if (!ok) return false;
  }
  return true;
}

// Every vector's rows start at the same column modulo 4: all blocks but the one where the
// band leaves column 0 (rows past the matrix count with the band start they would have).
bool BandLdlt::SamePhaseInEveryVector(int i, int block) const {
  for (int r = i + 4; r < i + block; ++r) {
    if (((Low(r) - Low(r - 4)) & 3) != 0) return false;
  }
  return true;
}

// Row `row` from column j_begin on; wr[k - DotStart(row)] holds w(k) for the columns before
// (zero left of the envelope). The row-at-a-time factorisation that defines L.
bool BandLdlt::FactoriseRowFrom(int row, int j_begin, double* wr) {
  const int start = DotStart(row);
  double* Li = Row(row);
  for (int j = std::max(j_begin, envelope_[row]); j < row; ++j) {
    const double* Lj = Row(j);
    double s = Li[j - row + b_];
    if (j > start) s -= Dot(wr, &Lj[start - j + b_], j - start);
    const double lij = s / d_[j];
    Li[j - row + b_] = lij;
    wr[j - start] = lij * d_[j];
  }
  double dii = Li[b_];
  if (row > start) dii -= Dot(wr, &Li[start - row + b_], row - start);
  if (dii == 0.0) return false;
  d_[row] = dii;
  return true;
}

// Solves L y = x in place, four rows at a time. Each row's sum keeps the row-at-a-time
// order, x(i) - L(i, Low(i)) y(Low(i)) - ... - L(i, i - 1) y(i - 1), but the four rows' sums
// run side by side up to column i (the latency of one long chain of subtractions, not the
// arithmetic, bounded the one-row loop), then the block's own triangle.
void BandLdlt::ForwardSubstitution(double* x) const {
  int i = 0;
  for (; b_ >= 4 && i + 4 <= m_; i += 4) {
    const double *L0 = Row(i) + b_ - i, *L1 = Row(i + 1) + b_ - i - 1, *L2 = Row(i + 2) + b_ - i - 2,
                 *L3 = Row(i + 3) + b_ - i - 3;  // Lr[k] = L(i + r, k)
    double s0 = x[i], s1 = x[i + 1], s2 = x[i + 2], s3 = x[i + 3];
    const int common = Low(i + 3);  // every row's band has started
    for (int k = Low(i); k < common; ++k) s0 -= L0[k] * x[k];
    for (int k = Low(i + 1); k < common; ++k) s1 -= L1[k] * x[k];
    for (int k = Low(i + 2); k < common; ++k) s2 -= L2[k] * x[k];
    for (int k = common; k < i; ++k) {
      const double xk = x[k];
      s0 -= L0[k] * xk;
      s1 -= L1[k] * xk;
      s2 -= L2[k] * xk;
      s3 -= L3[k] * xk;
    }
    x[i] = s0;
    s1 -= L1[i] * s0;
    s2 -= L2[i] * s0;
    s3 -= L3[i] * s0;
    x[i + 1] = s1;
    s2 -= L2[i + 1] * s1;
    s3 -= L3[i + 1] * s1;
    x[i + 2] = s2;
    s3 -= L3[i + 2] * s2;
    x[i + 3] = s3;
  }
  for (; i < m_; ++i) {
    const double* Li = Row(i) + b_ - i;
    double s = x[i];
    for (int k = Low(i); k < i; ++k) s -= Li[k] * x[k];
    x[i] = s;
  }
}

// Solves Lᵀ x = y in place, four rows at a time from the last. Each x(k) receives
// - L(i, k) x(i) from the rows i > k in descending order, as in the row-at-a-time loop; a
// block of rows i, ..., i - 3 does its triangle first, then the four updates of each
// earlier x(k) in one pass (one load and one store of x(k) instead of four).
void BandLdlt::BackSubstitution(double* x) const {
  int i = m_ - 1;
  for (; b_ >= 4 && i - 3 >= 0; i -= 4) {
    const double *L0 = Row(i) + b_ - i, *L1 = Row(i - 1) + b_ - i + 1, *L2 = Row(i - 2) + b_ - i + 2,
                 *L3 = Row(i - 3) + b_ - i + 3;  // Lr[k] = L(i - r, k)
    const double x0 = x[i];
    x[i - 1] -= L0[i - 1] * x0;
    x[i - 2] -= L0[i - 2] * x0;
    x[i - 3] -= L0[i - 3] * x0;
    const double x1 = x[i - 1];
    x[i - 2] -= L1[i - 2] * x1;
    x[i - 3] -= L1[i - 3] * x1;
    const double x2 = x[i - 2];
    x[i - 3] -= L2[i - 3] * x2;
    const double x3 = x[i - 3];
    // Columns in every row's band get all four updates; the first columns of the later
    // rows' bands only theirs.
    const int all = Low(i), three = Low(i - 1), two = Low(i - 2);
    for (int k = Low(i - 3); k < two; ++k) x[k] -= L3[k] * x3;
    for (int k = two; k < three; ++k) x[k] = (x[k] - L2[k] * x2) - L3[k] * x3;
    for (int k = three; k < all; ++k) x[k] = ((x[k] - L1[k] * x1) - L2[k] * x2) - L3[k] * x3;
    FourUpdates(x + all, L0 + all, L1 + all, L2 + all, L3 + all, i - 3 - all, x0, x1, x2, x3);
  }
  for (; i >= 0; --i) {
    const double xi = x[i];
    const double* Li = Row(i) + b_ - i;
    for (int k = Low(i); k < i; ++k) x[k] -= Li[k] * xi;
  }
}

void BandLdlt::Solve(Eigen::VectorXd& x) const {
  ForwardSubstitution(x.data());
  for (int i = 0; i < m_; ++i) x[i] /= d_[i];
  BackSubstitution(x.data());
}

}  // namespace clothmpc::fem_som
