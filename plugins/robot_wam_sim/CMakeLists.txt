# robot/wam_sim: the simulated Barrett WAM (docs/method.md §9). The kinematics, IK, joint servos
# and clipping live in the plug-in's core library (Eigen, nlohmann_json and the header-only
# SDK), which its tests and benchmark link too; the plug-in adds the SDK adapter and the rigid
# piece (core/mesh).
clothmpc_add_plugin(robot wam_sim SOURCES src/wam_sim_plugin.cc
  LINK clothmpc::mesh
  CORE_SOURCES src/wam_kinematics.cc src/wam_sim.cc src/wam_sim_config.cc
  CORE_LINK Eigen3::Eigen nlohmann_json::nlohmann_json)

if(CLOTHMPC_BUILD_TESTS)
  clothmpc_add_test(robot_wam_sim_test
    SOURCES tests/wam_kinematics_test.cc tests/wam_sim_test.cc tests/wam_sim_plugin_test.cc
    LINK clothmpc_robot_wam_sim_core clothmpc::mesh clothmpc::reference clothmpc::sdk
      clothmpc::test_support ${CMAKE_DL_LIBS}
    LABELS wam)
  # The C-vtable tests dlopen the built plug-in by its path.
  target_compile_definitions(robot_wam_sim_test PRIVATE
    CLOTHMPC_WAM_SIM_PLUGIN_PATH="$<TARGET_FILE:clothmpc_robot_wam_sim>"
    CLOTHMPC_WAM_SIM_TEST_DATA="${PROJECT_SOURCE_DIR}/configs/trajectories")
  add_dependencies(robot_wam_sim_test clothmpc_robot_wam_sim)
endif()

if(CLOTHMPC_BUILD_BENCHMARKS)
  clothmpc_add_plugin_benchmark(robot_wam_sim_benchmark
    SOURCES benchmarks/wam_sim_benchmark.cc LINK clothmpc_robot_wam_sim_core)
endif()
