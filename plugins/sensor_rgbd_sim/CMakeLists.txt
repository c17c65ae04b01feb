# sensor/rgbd_sim: a simulated Kinect (Embree 3 ray casting of the true cloth, depth noise,
# dropouts, moving occluders) and the cloth segmentation node that publishes the raw vision
# mesh (CLOTHMPC_FRAME_CAMERA_RAW). The simulation is a static PIC library that the plug-in,
# its tests and its benchmark link. Embree comes from Debian (libembree-dev 3.13).
find_package(embree 3 REQUIRED)

clothmpc_add_plugin(sensor rgbd_sim SOURCES src/sensor_rgbd_sim_plugin.cc
  CORE_SOURCES src/rgbd_sim.cc src/embree_renderer.cc src/grid_recovery.cc
  CORE_LINK clothmpc::mesh Eigen3::Eigen
  CORE_PRIVATE_LINK embree)

if(CLOTHMPC_BUILD_TESTS)
  # The tests run the simulated camera into the host's vision chain (core/vision).
  clothmpc_add_plugin_test(sensor_rgbd_sim_test
    PLUGIN clothmpc_sensor_rgbd_sim PATH_MACRO CLOTHMPC_RGBD_SIM_PLUGIN_PATH
    SOURCES tests/rgbd_sim_test.cc
    LINK clothmpc_sensor_rgbd_sim_core clothmpc::vision clothmpc::common clothmpc::test_support
    LABELS rgbd)
endif()

if(CLOTHMPC_BUILD_BENCHMARKS)
  clothmpc_add_plugin_benchmark(sensor_rgbd_sim_benchmark
    SOURCES benchmarks/rgbd_sim_benchmark.cc LINK clothmpc_sensor_rgbd_sim_core)
endif()
