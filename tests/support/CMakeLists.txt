# Test-only helpers without the host (any test may use them, a plug-in's own tests included):
# clothmpc/testing/.
add_library(clothmpc_test_support INTERFACE)
add_library(clothmpc::test_support ALIAS clothmpc_test_support)
target_include_directories(clothmpc_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/unit/include)
target_link_libraries(clothmpc_test_support INTERFACE clothmpc::sdk GTest::gtest ${CMAKE_DL_LIBS})

# Test-only helpers that need the host: the effect harness loads a built effect plug-in through
# the host's loader, so that every call of a plug-in's unit test crosses the C ABI as in a run.
add_library(clothmpc_effect_test_harness INTERFACE)
add_library(clothmpc::effect_test_harness ALIAS clothmpc_effect_test_harness)
target_include_directories(clothmpc_effect_test_harness INTERFACE
  ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(clothmpc_effect_test_harness INTERFACE clothmpc::loader clothmpc::mesh
  clothmpc::common Eigen3::Eigen)
