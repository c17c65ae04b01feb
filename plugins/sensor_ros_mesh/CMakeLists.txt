# sensor/ros_mesh: the cloth mesh of a ROS 1 vision node (roscpp from Debian; the message
# headers from core/ros_msgs).
clothmpc_add_plugin(sensor ros_mesh SOURCES src/ros_mesh_plugin.cc LINK clothmpc::ros_msgs)

if(CLOTHMPC_BUILD_TESTS)
  clothmpc_add_test(sensor_ros_mesh_test SOURCES tests/ros_mesh_test.cc
    LINK clothmpc::ros_msgs clothmpc::sdk ${CMAKE_DL_LIBS} LABELS ros)
  target_include_directories(sensor_ros_mesh_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/ros_support)
  target_compile_definitions(sensor_ros_mesh_test PRIVATE
    CLOTHMPC_ROS_MESH_PLUGIN_PATH="$<TARGET_FILE:clothmpc_sensor_ros_mesh>")
  add_dependencies(sensor_ros_mesh_test clothmpc_sensor_ros_mesh)
endif()
