#include "cpu_check.h"

#include "clothmpc/sdk/error.h"

namespace clothmpc::solver_sqp {

std::string MissingInstructions(bool built_for_avx2_fma, bool has_avx2, bool has_fma) {
  if (!built_for_avx2_fma || (has_avx2 && has_fma)) return "";
  if (!has_avx2 && !has_fma) return "AVX2 and FMA";
  return has_avx2 ? "FMA" : "AVX2";
}

void RequireBuiltInstructions() {
#if CLOTHMPC_SIMD_AVX2_FMA
  __builtin_cpu_init();
  const std::string missing = MissingInstructions(true, __builtin_cpu_supports("avx2") != 0,
                                                  __builtin_cpu_supports("fma") != 0);
  if (!missing.empty()) {
    throw sdk::Error("solver/sqp was built for AVX2 + FMA (CLOTHMPC_SIMD), and this processor has no " +
                     missing + "; rebuild on this computer (tools/setup) or with -DCLOTHMPC_SIMD=off");
  }
#endif
}

}  // namespace clothmpc::solver_sqp
