# model/linear_com: the linear mass-spring-damper COM (paper Sec. III-A; docs/method.md §1).
# The math is a static PIC library that the plug-in, its tests and its benchmark link.
clothmpc_add_plugin(model linear_com SOURCES src/linear_com_plugin.cc
  CORE_SOURCES src/linear_cloth_model.cc
  CORE_LINK clothmpc::mesh Eigen3::Eigen)

if(CLOTHMPC_BUILD_TESTS)
  clothmpc_add_test(model_linear_com_test SOURCES tests/linear_com_test.cc
    LINK clothmpc_model_linear_com_core ${CMAKE_DL_LIBS}
    DATA_PACK "LinearComLut[.]" "LinearComPlugin[.]")  # the authors' LUT
  # The C-vtable tests dlopen the built plug-in by its path.
  target_compile_definitions(model_linear_com_test PRIVATE
    CLOTHMPC_LINEAR_COM_PLUGIN_PATH="$<TARGET_FILE:clothmpc_model_linear_com>")
  add_dependencies(model_linear_com_test clothmpc_model_linear_com)
endif()

if(CLOTHMPC_BUILD_BENCHMARKS)
  add_executable(model_linear_com_benchmark benchmarks/linear_com_benchmark.cc)
  target_link_libraries(model_linear_com_benchmark PRIVATE clothmpc_model_linear_com_core
    benchmark::benchmark)
  clothmpc_set_warnings(model_linear_com_benchmark)
endif()
