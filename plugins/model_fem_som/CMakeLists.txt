# model/fem_som: the paper's SOM, the inextensible FEM cloth (docs/method.md §3).
clothmpc_add_plugin(model fem_som SOURCES src/fem_som_plugin.cc LINK  clothmpc::mesh
  CORE_SOURCES src/fem_cloth.cc
  CORE_LINK Eigen3::Eigen)

if(CLOTHMPC_BUILD_TESTS)
  clothmpc_add_test(model_fem_som_test SOURCES tests/fem_som_test.cc LINK clothmpc_model_fem_som_core clothmpc::mesh)
  clothmpc_add_test(model_fem_som_grasp_test SOURCES tests/rigid_grasp_test.cc LINK clothmpc_model_fem_som_core clothmpc::mesh)
endif()
if(CLOTHMPC_BUILD_BENCHMARKS)
  add_executable(model_fem_som_benchmark tests/fem_som_benchmark.cc)
  target_link_libraries(model_fem_som_benchmark PRIVATE clothmpc_model_fem_som_core clothmpc::mesh benchmark::benchmark)
endif()
