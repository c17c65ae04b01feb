# mpc: condensing, the open-loop problem with exact derivatives, the controller (local frame,
# sequences, warm start). Solver-agnostic: it speaks the SDK's clothmpc_problem.
clothmpc_add_package(mpc SOURCES src/condensing.cc src/problem.cc src/controller.cc src/tcp_pose_problem.cc
  PUBLIC clothmpc::sdk clothmpc::mesh Eigen3::Eigen PRIVATE clothmpc::common)
if(CLOTHMPC_BUILD_TESTS)
  clothmpc_add_test(mpc_problem_test SOURCES tests/problem_test.cc LINK clothmpc::mpc clothmpc::common)
endif()
