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
  // where none does (a few rows where the band leaves column 0, and the last ones).
  constexpr int kSse2Block = 4 * Sse2::kLanes;
  for (int i = 0; i < m_;) {
    bool ok;
    if (avx && SamePhaseInEveryVector(i, kWidestBlock)) {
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
// band leaves column 0, and the last one if it is short.
bool BandLdlt::SamePhaseInEveryVector(int i, int block) const {
  if (i + block > m_) return false;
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

void BandLdlt::Solve(Eigen::VectorXd& x) const {
  for (int i = 0; i < m_; ++i) {
    const double* Li = &band_[static_cast<size_t>(i) * (b_ + 1)];
    double s = x[i];
    for (int k = Low(i); k < i; ++k) s -= Li[k - i + b_] * x[k];
    x[i] = s;
  }
  for (int i = 0; i < m_; ++i) x[i] /= d_[i];
  for (int i = m_ - 1; i >= 0; --i) {
    const double xi = x[i];
    const double* Li = &band_[static_cast<size_t>(i) * (b_ + 1)];
    for (int k = Low(i); k < i; ++k) x[k] -= Li[k - i + b_] * xi;
  }
}

}  // namespace clothmpc::fem_som
