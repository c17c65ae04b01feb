# model/fem_som: the paper's SOM, the inextensible FEM cloth (docs/method.md §3).
clothmpc_add_plugin(model fem_som SOURCES src/fem_som_plugin.cc LINK  clothmpc::mesh
  CORE_SOURCES src/fem_cloth.cc src/band_ldlt.cc src/band_ldlt_avx.cc
  CORE_LINK Eigen3::Eigen)
# The band LDLᵀ's AVX kernel (used where the CPU has AVX; the same factor bit for bit as the
# SSE2 one): this file alone, and without -mfma, whose fused multiply-adds would round once.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64" AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set_source_files_properties(src/band_ldlt_avx.cc PROPERTIES COMPILE_OPTIONS "-mavx;-mno-fma")
endif()

if(CLOTHMPC_BUILD_TESTS)
  clothmpc_add_test(model_fem_som_test SOURCES tests/fem_som_test.cc LINK clothmpc_model_fem_som_core clothmpc::mesh)
  clothmpc_add_test(model_fem_som_grasp_test SOURCES tests/rigid_grasp_test.cc LINK clothmpc_model_fem_som_core clothmpc::mesh)
endif()
if(CLOTHMPC_BUILD_BENCHMARKS)
  add_executable(model_fem_som_benchmark tests/fem_som_benchmark.cc)
  target_link_libraries(model_fem_som_benchmark PRIVATE clothmpc_model_fem_som_core clothmpc::mesh benchmark::benchmark)
endif()
