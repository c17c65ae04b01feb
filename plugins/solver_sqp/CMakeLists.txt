# solver/sqp: an SQP method of our own for the condensed MPC problem (docs/method.md §2.1) that
# exploits its structure: the Lagrangian Hessian is block-diagonal per axis (GROUP_SEPARABLE)
# and the rigid link has Hp rows, so each QP is three small Cholesky factors and an Hp x Hp
# Schur complement. The solver is a static PIC library that the plug-in and its tests link.
set(sqp_core_sources src/settings.cc src/cpu_check.cc src/sqp_entry.cc src/block_qp.cc src/sqp_solver.cc)
set(sqp_baseline_sources src/settings.cc src/cpu_check.cc src/sqp_entry.cc)
clothmpc_add_plugin(solver sqp SOURCES src/plugin.cc
  CORE_SOURCES ${sqp_core_sources}
  CORE_LINK Eigen3::Eigen clothmpc::plugin_kit)
# The factors and the QP for CLOTHMPC_SIMD (cmake/clothmpc_simd.cmake). The options, the
# processor check and the handle the plug-in exports stay baseline, so that the plug-in loads and
# says why it cannot run on a processor without AVX2 (src/sqp_entry.h); plugin.cc, in the module,
# is baseline anyway.
clothmpc_simd_library(clothmpc_solver_sqp_core FLAGS ${CLOTHMPC_SIMD_FLAGS} BASELINE ${sqp_baseline_sources})

if(CLOTHMPC_BUILD_TESTS)
  # Its settings and its QP alone (on the core library). The solver on the problems of the
  # paper's closed loop, which the host runs, is tests/integration/sqp_solver_test.cc.
  clothmpc_add_test(solver_sqp_units_test SOURCES tests/sqp_units_test.cc
    LINK clothmpc_solver_sqp_core)
  # It makes the kernels' Eigen objects itself.
  clothmpc_simd_consumer(solver_sqp_units_test FLAGS ${CLOTHMPC_SIMD_FLAGS})

  # The same plug-in with its kernels built for this processor (AVX2 + FMA, when it has them),
  # whatever CLOTHMPC_SIMD says, so that the suite tests that build too and bench_mpc times it
  # beside the configured one in the same process. Not installed, and outside the plug-in folder
  # (the host would find two solver/sqp there); tests load it by its path.
  if(CLOTHMPC_NATIVE_SIMD_FLAGS)
    clothmpc_add_plugin(solver sqp_native NO_INSTALL SOURCES src/plugin.cc
      CORE_SOURCES ${sqp_core_sources}
      CORE_LINK Eigen3::Eigen clothmpc::plugin_kit)
    clothmpc_simd_library(clothmpc_solver_sqp_native_core FLAGS ${CLOTHMPC_NATIVE_SIMD_FLAGS}
      BASELINE ${sqp_baseline_sources})
    set_target_properties(clothmpc_solver_sqp_native PROPERTIES
      LIBRARY_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/lib/clothmpc/native_plugins")
    set(CLOTHMPC_SQP_NATIVE_PLUGIN "$<TARGET_FILE:clothmpc_solver_sqp_native>" CACHE INTERNAL "")
  else()
    set(CLOTHMPC_SQP_NATIVE_PLUGIN "" CACHE INTERNAL "")
  endif()
endif()
