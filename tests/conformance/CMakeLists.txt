# Conformance: every solver plug-in against one shared library of problems, loaded with dlopen
# through clothmpc_plugin_entry and the C vtable, as the host does.
clothmpc_add_test(solver_conformance_test
  SOURCES solver_conformance_test.cc
  LINK clothmpc::sdk Eigen3::Eigen ${CMAKE_DL_LIBS}
  LABELS conformance)
add_dependencies(solver_conformance_test clothmpc_solver_ipopt clothmpc_solver_nlopt clothmpc_solver_sqp)
target_compile_definitions(solver_conformance_test PRIVATE
  CLOTHMPC_SOLVER_IPOPT_PATH="$<TARGET_FILE:clothmpc_solver_ipopt>"
  CLOTHMPC_SOLVER_NLOPT_PATH="$<TARGET_FILE:clothmpc_solver_nlopt>"
  CLOTHMPC_SOLVER_SQP_PATH="$<TARGET_FILE:clothmpc_solver_sqp>")

# clothmpc_conformance: every plug-in of every kind found in the plug-in folder (discovered, not
# listed) against its kind's suite; installed with the SDK so that a third party runs it on their
# own plug-in (CLOTHMPC_CONFORMANCE_PLUGINS=lib.so clothmpc_conformance; docs/plugin-guide.md).
clothmpc_add_test(clothmpc_conformance
  SOURCES conformance.cc descriptor_conformance_test.cc model_conformance_test.cc
          observer_effect_conformance_test.cc robot_sensor_conformance_test.cc
  LINK clothmpc::sdk nlohmann_json::nlohmann_json ${CMAKE_DL_LIBS}
  LABELS conformance)
target_include_directories(clothmpc_conformance PRIVATE ${PROJECT_SOURCE_DIR}/tests/ros_support)
target_compile_definitions(clothmpc_conformance PRIVATE
  CLOTHMPC_CONFORMANCE_BUILD_PLUGIN_DIR="${CLOTHMPC_PLUGIN_OUTPUT_DIRECTORY}"
  CLOTHMPC_CONFORMANCE_ENTRIES_FILE="${CMAKE_CURRENT_SOURCE_DIR}/entries.json")
get_property(shipped_plugins GLOBAL PROPERTY CLOTHMPC_SHIPPED_PLUGINS)
add_dependencies(clothmpc_conformance ${shipped_plugins})
install(TARGETS clothmpc_conformance RUNTIME DESTINATION bin)
install(FILES entries.json DESTINATION share/clothmpc/conformance)
