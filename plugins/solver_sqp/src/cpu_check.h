// The check that this processor runs the instructions the solver's kernels were compiled for
// (CLOTHMPC_SIMD, cmake/clothmpc_simd.cmake). Compiled for the x86-64 baseline, so that it runs
// on any processor and says what is missing instead of an illegal instruction in a solve.
#ifndef CLOTHMPC_PLUGINS_SOLVER_SQP_CPU_CHECK_H_
#define CLOTHMPC_PLUGINS_SOLVER_SQP_CPU_CHECK_H_

#include <string>

namespace clothmpc::solver_sqp {

/// The instruction sets a build for AVX2 + FMA needs that a processor lacks, as "AVX2 and FMA",
/// "AVX2", "FMA" or "" (nothing missing; always "" for a build that does not use them).
std::string MissingInstructions(bool built_for_avx2_fma, bool has_avx2, bool has_fma);

/// @throws sdk::Error when this processor lacks an instruction set the kernels were built for,
///         naming it and the build option that makes a build without it.
void RequireBuiltInstructions();

}  // namespace clothmpc::solver_sqp

#endif  // CLOTHMPC_PLUGINS_SOLVER_SQP_CPU_CHECK_H_
