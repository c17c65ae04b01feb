# The conformance kit: discovery, loading as the host does, entries.json, ready instances.
add_library(clothmpc_conformance_kit STATIC conformance.cc)
target_link_libraries(clothmpc_conformance_kit PUBLIC clothmpc::sdk nlohmann_json::nlohmann_json
  GTest::gtest ${CMAKE_DL_LIBS})
target_include_directories(clothmpc_conformance_kit PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
  PRIVATE ${PROJECT_SOURCE_DIR}/tests/ros_support)
target_compile_definitions(clothmpc_conformance_kit PRIVATE
  CLOTHMPC_CONFORMANCE_BUILD_PLUGIN_DIR="${CLOTHMPC_PLUGIN_OUTPUT_DIRECTORY}"
  CLOTHMPC_CONFORMANCE_ENTRIES_FILE="${CMAKE_CURRENT_SOURCE_DIR}/entries.json")

# The shipped solvers' own settings (not part of the installed suite: it names those plug-ins).
clothmpc_add_test(solver_settings_test
  SOURCES solver_settings_test.cc
  LINK clothmpc_conformance_kit Eigen3::Eigen
  LABELS conformance)
add_dependencies(solver_settings_test clothmpc_solver_ipopt clothmpc_solver_nlopt clothmpc_solver_sqp)
target_compile_definitions(solver_settings_test PRIVATE
  CLOTHMPC_SOLVER_IPOPT_PATH="$<TARGET_FILE:clothmpc_solver_ipopt>"
  CLOTHMPC_SOLVER_NLOPT_PATH="$<TARGET_FILE:clothmpc_solver_nlopt>"
  CLOTHMPC_SOLVER_SQP_PATH="$<TARGET_FILE:clothmpc_solver_sqp>")

# clothmpc_conformance: every plug-in of every kind found in the plug-in folder (discovered, not
# listed) against its kind's suite; installed with the SDK so that a third party runs it on their
# own plug-in (CLOTHMPC_CONFORMANCE_PLUGINS=lib.so clothmpc_conformance; docs/plugin-guide.md).
clothmpc_add_test(clothmpc_conformance
  SOURCES descriptor_conformance_test.cc model_conformance_test.cc
          observer_effect_conformance_test.cc robot_sensor_conformance_test.cc
          solver_conformance_test.cc
  LINK clothmpc_conformance_kit Eigen3::Eigen
  LABELS conformance)
target_include_directories(clothmpc_conformance PRIVATE ${PROJECT_SOURCE_DIR}/tests/ros_support)
get_property(shipped_plugins GLOBAL PROPERTY CLOTHMPC_SHIPPED_PLUGINS)
add_dependencies(clothmpc_conformance ${shipped_plugins})
install(TARGETS clothmpc_conformance RUNTIME DESTINATION bin)
install(FILES entries.json DESTINATION share/clothmpc/conformance)

# The same suite on solver/sqp with its kernels built for this processor (AVX2 + FMA), which the
# plug-in folder does not hold unless CLOTHMPC_SIMD says so (plugins/solver_sqp/CMakeLists.txt).
if(CLOTHMPC_SQP_NATIVE_PLUGIN)
  add_test(NAME conformance_solver_sqp_native COMMAND clothmpc_conformance)
  set_tests_properties(conformance_solver_sqp_native PROPERTIES
    ENVIRONMENT "CLOTHMPC_CONFORMANCE_PLUGINS=${CLOTHMPC_SQP_NATIVE_PLUGIN}" LABELS conformance)
  add_dependencies(clothmpc_conformance clothmpc_solver_sqp_native)
endif()

# The same suite on the test-only third cloth of the cross-model set (tests/fixtures): the data
# it makes come from a model held to every model plug-in's contract.
add_test(NAME conformance_model_xpbd_cloth COMMAND clothmpc_conformance)
set_tests_properties(conformance_model_xpbd_cloth PROPERTIES
  ENVIRONMENT "CLOTHMPC_CONFORMANCE_PLUGINS=$<TARGET_FILE:clothmpc_model_xpbd_cloth>" LABELS "conformance;cross_model")
add_dependencies(clothmpc_conformance clothmpc_model_xpbd_cloth)
