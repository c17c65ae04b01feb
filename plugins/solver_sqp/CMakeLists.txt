# solver/sqp: an SQP method of our own for the condensed MPC problem (docs/method.md §2.1) that
# exploits its structure: the Lagrangian Hessian is block-diagonal per axis (GROUP_SEPARABLE)
# and the rigid link has Hp rows, so each QP is three small Cholesky factors and an Hp x Hp
# Schur complement. The solver is a static PIC library that the plug-in and its tests link.
clothmpc_add_plugin(solver sqp SOURCES src/plugin.cc
  CORE_SOURCES src/settings.cc src/block_qp.cc src/sqp_solver.cc
  CORE_LINK Eigen3::Eigen)

if(CLOTHMPC_BUILD_TESTS)
  clothmpc_add_test(solver_sqp_test SOURCES tests/sqp_solver_test.cc
    LINK clothmpc_solver_sqp_core clothmpc::mpc clothmpc::runner ${CMAKE_DL_LIBS})
  # The ABI tests load the built plug-ins by their paths (Ipopt is a reference); the recorded
  # closed loop of configs/default.json loads its plug-ins from <bin>/../lib/clothmpc/plugins.
  target_compile_definitions(solver_sqp_test PRIVATE
    CLOTHMPC_SOLVER_SQP_PATH="$<TARGET_FILE:clothmpc_solver_sqp>"
    CLOTHMPC_SOLVER_IPOPT_PATH="$<TARGET_FILE:clothmpc_solver_ipopt>")
  add_dependencies(solver_sqp_test clothmpc_solver_sqp clothmpc_solver_ipopt
    clothmpc_model_linear_com clothmpc_observer_none clothmpc_robot_ideal clothmpc_sensor_ideal)
endif()
