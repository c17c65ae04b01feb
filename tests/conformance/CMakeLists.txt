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
