// The FEM projection's band LDLᵀ as it was before the envelope skip and the blocks of 8
// rows (src/band_ldlt.h): 4 rows solved together, every dot product of the full band in
// Eigen's order. The benchmark runs the cloth with it and with BandLdlt in the same run
// (docs/models.md, the FEM's speed), through FemCloth::SetSchurFactorisation.
#ifndef CLOTHMPC_MODEL_FEM_SOM_TESTS_FOUR_ROW_BAND_LDLT_H_
#define CLOTHMPC_MODEL_FEM_SOM_TESTS_FOUR_ROW_BAND_LDLT_H_

#include <algorithm>
#include <vector>

#include <Eigen/Core>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "band_ldlt.h"

namespace clothmpc::fem_som {

class FourRowBandLdlt {
 public:
  /// Factorises band.values() in place (L there, D in band.pivots()); false on a zero pivot.
  bool operator()(BandLdlt& band) {
    m_ = band.size();
    b_ = band.bandwidth();
    band_ = band.values();
    d_ = band.pivots();
    w_.assign(static_cast<size_t>(b_ + kBlock) * kBlock, 0.0);
    row_w_.assign(b_ + kBlock, 0.0);
    for (int i = 0; i < m_; i += kBlock) {
      if (!FactoriseRows(i, std::min(kBlock, m_ - i))) return false;
    }
    return true;
  }

 private:
  static constexpr int kBlock = 4;  // rows solved together: 4 rows x 4 partial sums, 8 SSE registers

  // Eigen's packet math vectorises the reduction (a plain loop would need -ffast-math). For
  // a dot product of length n it adds term k to partial sum k mod 4 for the first 4 ⌊n/4⌋
  // terms, then ((s0 + s2) + t0) + ((s1 + s3) + t1) with the next pair t0, t1 when n mod 4
  // >= 2, then the odd last term (Eigen/src/Core/Redux.h, LinearVectorizedTraversal):
  // FactoriseRows reproduces that order.
  static double Dot(const double* a, const double* b, int length) {
    return Eigen::Map<const Eigen::VectorXd>(a, length).dot(Eigen::Map<const Eigen::VectorXd>(b, length));
  }

  // Rows i .. i + count - 1 (count <= kBlock); row r starts at column lo_r = max(0, i + r - b).
  bool FactoriseRows(int i, int count) {
    const int base = std::max(0, i - b_);
    int lo[kBlock];
    for (int r = 0; r < kBlock; ++r) lo[r] = r < count ? std::max(0, i + r - b_) : i + r;
    double* w = w_.data();  // w[(k - base) kBlock + r] = w_r(k), 0 left of lo_r and past count
    std::fill(w, w + static_cast<size_t>(i + count - base) * kBlock, 0.0);
    for (int j = base; j < i; ++j) {
      const double* Lj = Row(j) + (b_ - j);  // Lj[k] = L(j, k), k >= j - b
      // Row r's terms k < full[r] go to its four partial sums; the rest is its remainder.
      int full[kBlock], common = j;
      for (int r = 0; r < kBlock; ++r) {
        full[r] = j >= lo[r] ? lo[r] + 4 * ((j - lo[r]) / 4) : j;  // inactive rows add zeros
        common = std::min(common, full[r]);
      }
      // partial[q][r]: the terms k = base + q (mod 4) of row r; zeros left of lo_r add nothing.
      double partial[4][kBlock];
      int k = base;
      PartialSums(w, Lj, base, common, partial, k);
      for (; k < j; ++k) {  // the rows whose full part reaches further
        const double* wk = w + static_cast<size_t>(k - base) * kBlock;
        for (int r = 0; r < kBlock; ++r) {
          if (k < full[r]) partial[(k - base) & 3][r] += wk[r] * Lj[k];
        }
      }
      double* wj = w + static_cast<size_t>(j - base) * kBlock;
      for (int r = 0; r < count; ++r) {
        if (j < lo[r]) continue;  // left of row i + r's band
        double& a = Row(i + r)[j - (i + r) + b_];
        double s = a;
        const int length = j - lo[r];
        if (length > 0) {
          const int shift = lo[r] - base;  // Eigen's partial sum c is partial[(c + shift) & 3]
          double lane0 = partial[shift & 3][r] + partial[(2 + shift) & 3][r];
          double lane1 = partial[(1 + shift) & 3][r] + partial[(3 + shift) & 3][r];
          const double* wr = w + r;
          if (length % 4 >= 2) {
            lane0 += wr[static_cast<size_t>(full[r] - base) * kBlock] * Lj[full[r]];
            lane1 += wr[static_cast<size_t>(full[r] + 1 - base) * kBlock] * Lj[full[r] + 1];
          }
          double dot = lane0 + lane1;
          if (length % 2 == 1) dot += wr[static_cast<size_t>(j - 1 - base) * kBlock] * Lj[j - 1];
          s -= dot;
        }
        a = s / d_[j];
        wj[r] = a * d_[j];
      }
    }
    // The block's own triangle and pivots, row after row, as the row-at-a-time factorisation.
    for (int r = 0; r < count; ++r) {
      const int row = i + r;
      double* Li = Row(row);
      double* wr = row_w_.data();  // wr[k - lo_r] = w_r(k)
      for (int k = lo[r]; k < std::max(i, lo[r]); ++k) wr[k - lo[r]] = w[static_cast<size_t>(k - base) * kBlock + r];
      for (int j = std::max(i, lo[r]); j < row; ++j) {
        const double* Lj = Row(j);
        double s = Li[j - row + b_];
        if (j > lo[r]) s -= Dot(wr, &Lj[lo[r] - j + b_], j - lo[r]);
        const double lij = s / d_[j];
        Li[j - row + b_] = lij;
        wr[j - lo[r]] = lij * d_[j];
      }
      double dii = Li[b_];
      if (row > lo[r]) dii -= Dot(wr, &Li[lo[r] - row + b_], row - lo[r]);
      if (dii == 0.0) return false;
      d_[row] = dii;
    }
    return true;
  }

  // partial[q][r] = Σ w_r(k) Lj[k] over k in [base, end) with k - base = q (mod 4), each in
  // increasing k; end - base is a multiple of 4 up to `common`. Leaves k at end.
  static void PartialSums(const double* w, const double* Lj, int base, int common,
                          double (&partial)[4][kBlock], int& k) {
#if defined(__SSE2__)
    __m128d lo[4], hi[4];  // rows 0-1 and 2-3 of partial[q]
    for (int q = 0; q < 4; ++q) lo[q] = hi[q] = _mm_setzero_pd();
    for (; k + 4 <= common; k += 4) {
      const double* wk = w + static_cast<size_t>(k - base) * kBlock;
      for (int q = 0; q < 4; ++q) {
        const __m128d l = _mm_set1_pd(Lj[k + q]);
        lo[q] = _mm_add_pd(lo[q], _mm_mul_pd(_mm_loadu_pd(wk + q * kBlock), l));
        hi[q] = _mm_add_pd(hi[q], _mm_mul_pd(_mm_loadu_pd(wk + q * kBlock + 2), l));
      }
    }
    for (int q = 0; q < 4; ++q) {
      _mm_storeu_pd(&partial[q][0], lo[q]);
      _mm_storeu_pd(&partial[q][2], hi[q]);
    }
#else
    for (int q = 0; q < 4; ++q) {
      for (int r = 0; r < kBlock; ++r) partial[q][r] = 0.0;
    }
    for (; k + 4 <= common; k += 4) {
      const double* wk = w + static_cast<size_t>(k - base) * kBlock;
      for (int q = 0; q < 4; ++q) {
        for (int r = 0; r < kBlock; ++r) partial[q][r] += wk[q * kBlock + r] * Lj[k + q];
      }
    }
#endif
  }

  double* Row(int i) { return band_ + static_cast<size_t>(i) * (b_ + 1); }

  int m_ = 0, b_ = 0;
  double *band_ = nullptr, *d_ = nullptr;
  std::vector<double> w_, row_w_;
};

}  // namespace clothmpc::fem_som

#endif  // CLOTHMPC_MODEL_FEM_SOM_TESTS_FOUR_ROW_BAND_LDLT_H_
