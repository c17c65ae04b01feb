# robot/wam_sim: the simulated Barrett WAM (method-notes §9). The kinematics, IK, joint servos
# and clipping live in a static PIC library that depends on Eigen (and nlohmann_json for the
# entry reader) but not on the SDK, so that a ROS simulator node can link it too; the plug-in
# adds the SDK adapter and the rigid piece (core/mesh).
add_library(clothmpc_wam_core STATIC
  src/wam_kinematics.cc src/wam_sim.cc src/wam_sim_config.cc)
target_include_directories(clothmpc_wam_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(clothmpc_wam_core PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json)
set_target_properties(clothmpc_wam_core PROPERTIES POSITION_INDEPENDENT_CODE ON
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_compile_features(clothmpc_wam_core PUBLIC cxx_std_17)
clothmpc_set_warnings(clothmpc_wam_core)

clothmpc_add_plugin(robot wam_sim SOURCES src/wam_sim_plugin.cc
  LINK clothmpc_wam_core clothmpc::mesh)
clothmpc_set_warnings(clothmpc_robot_wam_sim)

if(CLOTHMPC_BUILD_TESTS)
  clothmpc_add_test(robot_wam_sim_test
    SOURCES tests/wam_kinematics_test.cc tests/wam_sim_test.cc tests/wam_sim_plugin_test.cc
    LINK clothmpc_wam_core clothmpc::mesh clothmpc::reference clothmpc::sdk ${CMAKE_DL_LIBS}
    LABELS wam)
  # The C-vtable tests dlopen the built plug-in by its path.
  target_compile_definitions(robot_wam_sim_test PRIVATE
    CLOTHMPC_WAM_SIM_PLUGIN_PATH="$<TARGET_FILE:clothmpc_robot_wam_sim>"
    CLOTHMPC_WAM_SIM_TEST_DATA="${PROJECT_SOURCE_DIR}/configs/trajectories")
  add_dependencies(robot_wam_sim_test clothmpc_robot_wam_sim)
endif()

if(CLOTHMPC_BUILD_BENCHMARKS)
  add_executable(robot_wam_sim_benchmark benchmarks/wam_sim_benchmark.cc)
  target_link_libraries(robot_wam_sim_benchmark PRIVATE clothmpc_wam_core benchmark::benchmark)
  clothmpc_set_warnings(robot_wam_sim_benchmark)
endif()
