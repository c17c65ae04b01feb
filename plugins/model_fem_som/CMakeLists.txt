# model/fem_som: the paper's SOM, the inextensible FEM cloth (method-notes §3.1).
add_library(clothmpc_fem_som_core STATIC src/fem_cloth.cc)
target_include_directories(clothmpc_fem_som_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(clothmpc_fem_som_core PUBLIC Eigen3::Eigen)
set_target_properties(clothmpc_fem_som_core PROPERTIES POSITION_INDEPENDENT_CODE ON
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
clothmpc_set_warnings(clothmpc_fem_som_core)

clothmpc_add_plugin(model fem_som SOURCES src/fem_som_plugin.cc LINK clothmpc_fem_som_core clothmpc::mesh)

if(CLOTHMPC_BUILD_TESTS)
  clothmpc_add_test(model_fem_som_test SOURCES tests/fem_som_test.cc LINK clothmpc_fem_som_core clothmpc::mesh)
endif()
if(CLOTHMPC_BUILD_BENCHMARKS)
  add_executable(model_fem_som_benchmark tests/fem_som_benchmark.cc)
  target_link_libraries(model_fem_som_benchmark PRIVATE clothmpc_fem_som_core clothmpc::mesh benchmark::benchmark)
endif()
