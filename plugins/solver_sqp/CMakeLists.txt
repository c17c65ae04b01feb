# solver/sqp: an SQP method of our own for the condensed MPC problem (docs/method.md §2.1) that
# exploits its structure: the Lagrangian Hessian is block-diagonal per axis (GROUP_SEPARABLE)
# and the rigid link has Hp rows, so each QP is three small Cholesky factors and an Hp x Hp
# Schur complement. The solver is a static PIC library that the plug-in and its tests link.
clothmpc_add_plugin(solver sqp SOURCES src/plugin.cc
  CORE_SOURCES src/settings.cc src/block_qp.cc src/sqp_solver.cc
  CORE_LINK Eigen3::Eigen clothmpc::plugin_kit)

if(CLOTHMPC_BUILD_TESTS)
  # Its settings and its QP alone (on the core library). The solver on the problems of the
  # paper's closed loop, which the host runs, is tests/integration/sqp_solver_test.cc.
  clothmpc_add_test(solver_sqp_units_test SOURCES tests/sqp_units_test.cc
    LINK clothmpc_solver_sqp_core)
endif()
