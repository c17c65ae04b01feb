# mesh: node order, state layout, sub-meshes, resampling, local frame, TCP pose, rigid piece.
# Re-exported to plug-ins on purpose (they link it statically).
clothmpc_add_package(mesh SOURCES src/mesh.cc src/frames.cc
  PUBLIC Eigen3::Eigen clothmpc::common)
if(CLOTHMPC_BUILD_TESTS)
  clothmpc_add_test(mesh_test SOURCES tests/mesh_test.cc LINK clothmpc::mesh)
endif()
install(DIRECTORY include/ DESTINATION include)
