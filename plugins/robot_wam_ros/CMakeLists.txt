# robot/wam_ros: the WAM over ROS 1 (roscpp from Debian; the message headers from core/ros_msgs).
clothmpc_add_plugin(robot wam_ros SOURCES src/wam_ros_plugin.cc
  LINK clothmpc::ros_msgs clothmpc::mesh Eigen3::Eigen)

if(CLOTHMPC_BUILD_TESTS)
  # The watchdog and the topics against a fake WAM driver in the test process (its own master
  # on loopback; tests/ros_support).
  clothmpc_add_plugin_test(robot_wam_ros_test
    PLUGIN clothmpc_robot_wam_ros PATH_MACRO CLOTHMPC_WAM_ROS_PLUGIN_PATH
    SOURCES tests/wam_ros_test.cc
    LINK clothmpc::ros_msgs clothmpc::sdk clothmpc::test_support Eigen3::Eigen LABELS ros)
  target_include_directories(robot_wam_ros_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/ros_support)
endif()
