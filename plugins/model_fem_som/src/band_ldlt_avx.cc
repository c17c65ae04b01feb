// BandLdlt's block kernel with AVX vectors: 16 rows, 4 per vector. CMake compiles this file
// alone with -mavx (not -mfma: a fused multiply-add would round once where the SSE2 code
// rounds twice). It includes nothing that other files compile without AVX, so no AVX code
// can stand in for theirs, and it runs only where the CPU has AVX (BandLdlt::Widest, in
// band_ldlt.cc, which asks the CPU).
#include "band_ldlt_blocks.h"

#if defined(__AVX__) && !defined(__FMA__)
#include <immintrin.h>
#endif

namespace clothmpc::fem_som::band_ldlt_blocks {

#if defined(__AVX__) && !defined(__FMA__)
namespace {

struct Avx {
  static constexpr int kLanes = 4;
  using T = __m256d;
  static T Load(const double* p) { return _mm256_load_pd(p); }  // p 32-byte aligned
  static void Store(double* out, T a) { _mm256_store_pd(out, a); }
  static T Splat(double v) { return _mm256_set1_pd(v); }
  static T Zero() { return _mm256_setzero_pd(); }
  static T Add(T a, T b) { return _mm256_add_pd(a, b); }
  static T Sub(T a, T b) { return _mm256_sub_pd(a, b); }
  static T Mul(T a, T b) { return _mm256_mul_pd(a, b); }
  static T Div(T a, T b) { return _mm256_div_pd(a, b); }
};

}  // namespace

bool AvxKernelBuilt() { return true; }
bool FactoriseBlockAvx(const BandView& v, int i) { return FactoriseBlock<Avx>(v, i); }
#else
bool AvxKernelBuilt() { return false; }
bool FactoriseBlockAvx(const BandView&, int) { return false; }
#endif

}  // namespace clothmpc::fem_som::band_ldlt_blocks
