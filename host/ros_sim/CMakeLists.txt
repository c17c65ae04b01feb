# clothmpc_wam_sim_node: the real setup's ROS side simulated (a WAM with its Cartesian
# controller, a Kinect with the segmentation node) from a clothmpc config's /som, /robot and
# /sensor, created through the loader exactly as `clothmpc run` creates them (host/runner's
# LoadAndValidate + Build). A host program, not a plug-in and not part of `clothmpc`: it is a
# separate ROS node, as the robot driver it stands for.
add_executable(clothmpc_wam_sim_node src/wam_sim_node.cc)
target_link_libraries(clothmpc_wam_sim_node PRIVATE clothmpc::runner clothmpc::ros_msgs clothmpc::mesh
  clothmpc::common)
clothmpc_set_warnings(clothmpc_wam_sim_node)
install(TARGETS clothmpc_wam_sim_node RUNTIME DESTINATION bin)
