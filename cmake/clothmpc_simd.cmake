# CLOTHMPC_SIMD: which vector instructions the numeric kernels that opt in (solver/sqp's
# factors and QP) are compiled for.
#   off     (default) the x86-64 baseline (SSE2), as everything else: the same bits on every
#           x86-64, so every documented closed loop reproduces anywhere. The full scheme
#           amplifies a solve's rounding: the default run's KPI1 is 27.6295 mm here and
#           27.53 mm with the kernels below (docs/results.md, "Speed of the MPC solve");
#   native  AVX2 + FMA when the compiler and the machine that builds have them (else the
#           baseline): the build for a robot's control computer, whose solves then run about
#           a fifth faster (n 4, Hp 25: 0.068-0.070 ms against 0.084-0.089; docs/results.md);
#   avx2    AVX2 + FMA without looking at this machine (a build for another such computer).
# A plug-in whose kernels are built for AVX2 checks the processor before they run and refuses
# with a clear error on one without it, rather than dying on an illegal instruction.
set(CLOTHMPC_SIMD "off" CACHE STRING "Vector instructions of the opted-in numeric kernels: off, native, avx2")
set_property(CACHE CLOTHMPC_SIMD PROPERTY STRINGS off native avx2)
if(NOT CLOTHMPC_SIMD MATCHES "^(off|native|avx2)$")
  message(FATAL_ERROR "CLOTHMPC_SIMD is '${CLOTHMPC_SIMD}'; allowed: off, native, avx2")
endif()

# CLOTHMPC_NATIVE_SIMD_FLAGS: AVX2 + FMA if this machine and compiler have them, whatever
# CLOTHMPC_SIMD says (the suite and bench_mpc also build solver/sqp that way, to test and time
# that build beside the configured one).
set(CLOTHMPC_NATIVE_SIMD_FLAGS "")
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  include(CheckCXXCompilerFlag)
  check_cxx_compiler_flag("-mavx2 -mfma" CLOTHMPC_COMPILER_HAS_AVX2_FMA)
  if(CLOTHMPC_COMPILER_HAS_AVX2_FMA AND NOT CMAKE_CROSSCOMPILING)
    include(CheckCXXSourceRuns)
    check_cxx_source_runs([=[
      int main() {
        __builtin_cpu_init();
        return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") ? 0 : 1;
      }]=] CLOTHMPC_BUILD_CPU_HAS_AVX2_FMA)
    if(CLOTHMPC_BUILD_CPU_HAS_AVX2_FMA)
      set(CLOTHMPC_NATIVE_SIMD_FLAGS -mavx2 -mfma)
    endif()
  endif()
endif()

set(CLOTHMPC_SIMD_FLAGS "")
if(CLOTHMPC_SIMD STREQUAL "native")
  set(CLOTHMPC_SIMD_FLAGS ${CLOTHMPC_NATIVE_SIMD_FLAGS})
elseif(CLOTHMPC_SIMD STREQUAL "avx2")
  if(NOT CLOTHMPC_COMPILER_HAS_AVX2_FMA)
    message(FATAL_ERROR "CLOTHMPC_SIMD=avx2, but ${CMAKE_CXX_COMPILER} does not accept -mavx2 -mfma")
  endif()
  set(CLOTHMPC_SIMD_FLAGS -mavx2 -mfma)
endif()
if(CLOTHMPC_SIMD_FLAGS)
  message(STATUS "clothmpc: solver/sqp's kernels built for AVX2 + FMA (CLOTHMPC_SIMD=${CLOTHMPC_SIMD})")
else()
  message(STATUS "clothmpc: solver/sqp's kernels built for the x86-64 baseline (CLOTHMPC_SIMD=${CLOTHMPC_SIMD})")
endif()

# Compiles TARGET (a plug-in's core library) with FLAGS (empty: the baseline), except its BASELINE
# sources (called in TARGET's folder), and defines CLOTHMPC_SIMD_AVX2_FMA=0/1 for TARGET and what
# links it. The
# baseline sources are what the plug-in's entry calls before the processor check (the options,
# the check, an opaque handle to the kernels): they include no Eigen header, because Eigen's
# heap alignment follows the instruction set, and neither may any baseline code that shares an
# Eigen object with the kernels. The module's object comes first on its link line and the
# archive's baseline members are pulled before the kernels', so an inline function both
# instantiate is the baseline copy.
function(clothmpc_simd_library target)
  cmake_parse_arguments(ARG "" "" "FLAGS;BASELINE" ${ARGN})
  if(ARG_FLAGS)
    target_compile_options(${target} PRIVATE ${ARG_FLAGS})
    # -mno-avx also turns off AVX2 and FMA, whatever the target's options said before it.
    set_source_files_properties(${ARG_BASELINE} PROPERTIES COMPILE_OPTIONS "-mno-avx")
    target_compile_definitions(${target} PUBLIC CLOTHMPC_SIMD_AVX2_FMA=1)
  else()
    target_compile_definitions(${target} PUBLIC CLOTHMPC_SIMD_AVX2_FMA=0)
  endif()
endfunction()

# A test that makes the kernels' Eigen objects itself (and shares none with other libraries) is
# compiled as they are (FLAGS as given to clothmpc_simd_library).
function(clothmpc_simd_consumer target)
  cmake_parse_arguments(ARG "" "" "FLAGS" ${ARGN})
  if(ARG_FLAGS)
    target_compile_options(${target} PRIVATE ${ARG_FLAGS})
  endif()
endfunction()
