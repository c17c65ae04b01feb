// The block kernel of BandLdlt (band_ldlt.h), written once for any vector width: compiled
// with SSE2 in band_ldlt.cc and with AVX in band_ldlt_avx.cc. It uses no Eigen and no
// library function that does floating-point work, and everything here has internal
// linkage, so that no code compiled for AVX can be shared with, or replace, the SSE2 code.
//
// A block is 4 W rows (W lanes per vector): vector p holds the rows i + p,
// i + p + 4, ..., whose bands all start at the same column modulo 4, so that the W lanes
// add their dot products' terms to the same four partial sums and have the same remainder:
// every lane follows Eigen's order for its own row (band_ldlt.h) with one instruction.
// The last block may reach past the matrix's m rows: rows r >= m are the identity's (1 on
// the diagonal, nothing left of it), in lanes of their own; no row of the matrix reads
// them, and nothing of them is written back.
#ifndef CLOTHMPC_MODEL_FEM_SOM_BAND_LDLT_BLOCKS_H_
#define CLOTHMPC_MODEL_FEM_SOM_BAND_LDLT_BLOCKS_H_

#include <cstddef>

namespace clothmpc::fem_som::band_ldlt_blocks {

/// The band and the scratch a block needs (all owned by BandLdlt).
struct BandView {
  double* band;          ///< entry (r, k) at band[r (b + 1) + k - r + b]
  double* pivots;        ///< D
  const int* envelope;   ///< column of each row's first non-zero
  double* w;             ///< (b + 2 R) R doubles for blocks of R rows, 32-byte aligned
  double* l;             ///< as many, 32-byte aligned
  double* row_scratch;   ///< b + 2 R doubles
  int m, b;
};

namespace {

inline int Low(int row, int b) { return row > b ? row - b : 0; }

// Rows i .. i + 4 W - 1, each of whose vectors p has rows starting at the same column
// modulo 4.
template <class V>
class Block {
 public:
  using T = typename V::T;
  static constexpr int W = V::kLanes, kRows = 4 * W;

  // Copies the block's rows of A into the lanes of l (see l_).
  Block(const BandView& v, int i) : v_(v), i_(i), base_(Low(i, v.b)), end_(i + kRows) {
    int j_begin = i;
    for (int r = i; r < end_; ++r) j_begin = Envelope(r) < j_begin ? Envelope(r) : j_begin;
    j_begin_ = j_begin;
    // Every product left of the block's first envelope column vanishes: the columns start
    // there, in a multiple of 4 from base, so each term keeps its partial sum (k - base) mod 4.
    k_begin_ = base_ + 4 * ((j_begin - base_) / 4);
    // l is A, zero outside each row's envelope .. diagonal; w is written column by column
    // from j_begin on (Factorise), so only its columns before that are cleared here.
    for (size_t e = 0; e < At(end_); ++e) v.l[e] = 0.0;
    for (size_t e = 0; e < At(j_begin_); ++e) v.w[e] = 0.0;
    for (int r = i; r < end_; ++r) {
      double* lr = v.l + Lane(r);
      if (r >= v.m) {  // a row past the matrix: 1 on its diagonal, 0 left of it
        lr[At(r)] = 1.0;
        continue;
      }
      for (int k = v.envelope[r]; k <= r; ++k) lr[At(k)] = Entry(r, k);  // A is 0 left of it
    }
    for (int p = 0; p < 4; ++p) {
      shift_[p] = (Low(i + p, v.b) - base_) & 3;
      first_[p] = i + p;
      for (int r = i + p; r < end_; r += 4) first_[p] = Envelope(r) < first_[p] ? Envelope(r) : first_[p];
    }
  }

  // Column after column: L(r, j) for the rows below j, the pivot D(j) at r = j; each row's L
  // goes back into the band at its own column (RowOfL). Returns false on a zero pivot.
  bool Factorise() {
    for (int j = j_begin_; j < end_; ++j) {
      const double* L = RowOfL(j);
      int full[4];  // columns < full[p] go to vector p's four partial sums, the rest is its remainder
      bool active[4];  // a vector none of whose rows has column j holds zeros there
      for (int p = 0; p < 4; ++p) {
        full[p] = j - ((j - base_ - shift_[p]) & 3);
        active[p] = j >= first_[p] && j <= i_ + p + 4 * (W - 1);
      }
      T s[4];  // A(r, j) - dot for every row r
      for (int p = 0; p < 4; ++p) s[p] = V::Zero();
      Dots(j, L, full, active, s);
      double pivot;  // D(j)
      if (j >= i_) {
        alignas(32) double sj[W];
        V::Store(sj, s[(j - i_) % 4]);
        pivot = sj[(j - i_) / 4];
        if (pivot == 0.0) return false;
        if (j < v_.m) v_.pivots[j] = pivot;
      } else {
        pivot = v_.pivots[j];
      }
      const T dj = V::Splat(pivot);
      for (int p = 0; p < 4; ++p) {
        if (!active[p]) {  // its rows' L and w are 0 in column j
          V::Store(v_.w + At(j) + W * p, V::Zero());
          continue;
        }
        const T lij = V::Div(s[p], dj);
        V::Store(v_.l + At(j) + W * p, lij);
        V::Store(v_.w + At(j) + W * p, V::Mul(lij, dj));
      }
      // Rows at or above column j keep w(j) = 0, so that their unused lanes stay small.
      for (int r = i_; r <= j && r < end_; ++r) v_.w[At(j) + Lane(r)] = 0.0;
    }
    return true;
  }

 private:
  double& Entry(int r, int k) const { return v_.band[static_cast<size_t>(r) * (v_.b + 1) + (k - r + v_.b)]; }
  int Lane(int r) const { return W * ((r - i_) & 3) + ((r - i_) >> 2); }
  int Envelope(int r) const { return r < v_.m ? v_.envelope[r] : r; }
  size_t At(int k) const { return static_cast<size_t>(k - k_begin_) * kRows; }

  // L[k - k_begin] = L(j, k): a row of the band, or a row of the block gathered from its lane.
  // A row of the block is complete when its own column comes: it goes into the band then,
  // from its envelope on (left of it the band keeps A's zeros), copied from the gathered row.
  const double* RowOfL(int j) const {
    if (j < i_) return &Entry(j, k_begin_);
    const double* lj = v_.l + Lane(j);
    double* row = v_.row_scratch;
    for (int k = k_begin_; k < j; ++k) row[k - k_begin_] = lj[At(k)];
    if (j < v_.m) {
      for (int k = v_.envelope[j]; k < j; ++k) Entry(j, k) = row[k - k_begin_];
    }
    return row;
  }

  T Term(int k, int p, const double* L) const {  // w(k) L(j, k) of vector p; w is 0 left of k_begin
    if (k < k_begin_) return V::Zero();
    return V::Mul(V::Load(v_.w + At(k) + W * p), V::Splat(L[k - k_begin_]));
  }

  // s[p] = A(r, j) - Σ_k w_r(k) L(j, k) for the rows r of the active vectors, in Eigen's order.
  void Dots(int j, const double* L, const int (&full)[4], const bool (&active)[4], T (&s)[4]) const {
    int common = j;
    for (int p = 0; p < 4; ++p) common = full[p] < common ? full[p] : common;
    T partial[4][4];  // partial[q][p]: the columns k = base + q (mod 4)
    for (int q = 0; q < 4; ++q) {
      for (int p = 0; p < 4; ++p) partial[q][p] = V::Zero();
    }
    // Two vectors at a time: their 8 partial sums, the broadcast and a product fit the 16
    // registers (all four at once would spill partial sums to memory).
    const int k_end = k_begin_ + 4 * ((common - k_begin_) / 4);
    for (int p0 = 0; p0 < 4; p0 += 2) {
      if (!active[p0] && !active[p0 + 1]) continue;
      for (int k = k_begin_; k < k_end; k += 4) {
        const double* wk = v_.w + At(k) + W * p0;
        for (int q = 0; q < 4; ++q) {
          const T lq = V::Splat(L[k - k_begin_ + q]);
          partial[q][p0] = V::Add(partial[q][p0], V::Mul(V::Load(wk + q * kRows), lq));
          partial[q][p0 + 1] = V::Add(partial[q][p0 + 1], V::Mul(V::Load(wk + q * kRows + W), lq));
        }
      }
    }
    for (int k = k_end < k_begin_ ? k_begin_ : k_end; k < j; ++k) {  // vectors whose partial sums reach further
      for (int p = 0; p < 4; ++p) {
        if (active[p] && k < full[p]) partial[(k - base_) & 3][p] = V::Add(partial[(k - base_) & 3][p], Term(k, p, L));
      }
    }
    for (int p = 0; p < 4; ++p) {
      if (!active[p]) continue;
      // Eigen's order: (s0 + s2) and (s1 + s3), the pair of the remainder, then its odd term.
      T lane0 = V::Add(partial[shift_[p]][p], partial[(2 + shift_[p]) & 3][p]);
      T lane1 = V::Add(partial[(1 + shift_[p]) & 3][p], partial[(3 + shift_[p]) & 3][p]);
      const int remainder = j - full[p];
      if (remainder >= 2) {
        lane0 = V::Add(lane0, Term(full[p], p, L));
        lane1 = V::Add(lane1, Term(full[p] + 1, p, L));
      }
      T dot = V::Add(lane0, lane1);
      if (remainder & 1) dot = V::Add(dot, Term(j - 1, p, L));
      // A row whose band starts at j has an empty dot product: dot is then +0 (sums of ±0
      // that start at +0), and a - (+0) is a, as in the row-at-a-time code that skips it.
      s[p] = V::Sub(V::Load(v_.l + At(j) + W * p), dot);
    }
  }

  const BandView& v_;
  // The block's rows column after column, in the lanes of their vectors: x[(k - k_begin)
  // 4 W + W p + lane] is entry k of row i + p + 4 lane, for x = v_.w and v_.l. w holds
  // w(k) = L(r, k) D(k); l holds A(r, k) (0 outside the band), replaced by L(r, k) as the
  // columns are done. Left of a row's envelope both come out ±0 (A is 0 there, so every term
  // of its dot products is ±0) and l is not copied back; a lane's results right of the
  // diagonal are never used.
  const int i_, base_, end_;
  int j_begin_, k_begin_;
  int shift_[4];  // the band of vector p's rows starts at column base + shift_[p] (mod 4)
  int first_[4];  // vector p has rows to compute in the columns first_[p] .. i + p + 4 (W - 1)
};

template <class V>
bool FactoriseBlock(const BandView& v, int i) {
  return Block<V>(v, i).Factorise();
}

}  // namespace
}  // namespace clothmpc::fem_som::band_ldlt_blocks

#endif  // CLOTHMPC_MODEL_FEM_SOM_BAND_LDLT_BLOCKS_H_
