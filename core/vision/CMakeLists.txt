# vision: the paper's vision processing chain (docs/method.md §2.5, the authors' update_som and
# calibration nodes): reorder, NaN fill, calibration of the camera pose, camera -> world,
# finite-difference velocities. The host runs it on CLOTHMPC_FRAME_CAMERA_RAW measurements.
clothmpc_add_package(vision SOURCES src/reorder.cc src/calibration.cc src/chain.cc
  PUBLIC clothmpc::sdk clothmpc::mesh Eigen3::Eigen PRIVATE clothmpc::common)
if(CLOTHMPC_BUILD_TESTS)
  clothmpc_add_test(vision_test SOURCES tests/vision_test.cc LINK clothmpc::vision
    clothmpc::common LABELS vision)
endif()
