# model/linear_com: the linear mass-spring-damper COM (paper Sec. III-A; docs/method.md §1).
# The math is a static PIC library that the plug-in, its tests and its benchmark link.
clothmpc_add_plugin(model linear_com SOURCES src/linear_com_plugin.cc
  CORE_SOURCES src/linear_cloth_model.cc
  CORE_LINK clothmpc::mesh Eigen3::Eigen)

if(CLOTHMPC_BUILD_TESTS)
  clothmpc_add_plugin_test(model_linear_com_test
    PLUGIN clothmpc_model_linear_com PATH_MACRO CLOTHMPC_LINEAR_COM_PLUGIN_PATH
    SOURCES tests/linear_com_test.cc LINK clothmpc_model_linear_com_core clothmpc::test_support
    DATA_PACK "LinearComLut[.]" "LinearComPlugin[.]")  # the authors' LUT
endif()

if(CLOTHMPC_BUILD_BENCHMARKS)
  clothmpc_add_plugin_benchmark(model_linear_com_benchmark
    SOURCES benchmarks/linear_com_benchmark.cc LINK clothmpc_model_linear_com_core)
  target_include_directories(model_linear_com_benchmark PRIVATE tests)  # lut_n4_ts002.h
endif()
