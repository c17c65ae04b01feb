# sensor/ros_mesh: the cloth mesh of a ROS 1 vision node (roscpp from Debian; the message
# headers from core/ros_msgs).
clothmpc_add_plugin(sensor ros_mesh SOURCES src/ros_mesh_plugin.cc LINK clothmpc::ros_msgs)

if(CLOTHMPC_BUILD_TESTS)
  clothmpc_add_plugin_test(sensor_ros_mesh_test
    PLUGIN clothmpc_sensor_ros_mesh PATH_MACRO CLOTHMPC_ROS_MESH_PLUGIN_PATH
    SOURCES tests/ros_mesh_test.cc LINK clothmpc::ros_msgs clothmpc::sdk clothmpc::test_support
    LABELS ros)
  target_include_directories(sensor_ros_mesh_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/ros_support)
endif()
