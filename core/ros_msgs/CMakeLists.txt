# ros_msgs: ROS 1 for clothmpc (docs/ros.md). roscpp and the standard
# messages come from Debian (tools/setup); the authors' three custom messages, which are not
# published, are defined in msg/ (the assumed definitions are documented there and in the
# docs/ros.md) and their C++ headers are generated at build time by gencpp, so that the MD5 sums
# and the embedded definitions are exactly what a catkin build of the same .msg files gives.
# Header-only: an INTERFACE target with the generated headers, roscpp and the helpers in
# include/clothmpc/ros_msgs/ (topic names, conversions, a loopback master for tests).
pkg_check_modules(ROSCPP IMPORTED_TARGET roscpp std_msgs geometry_msgs sensor_msgs rosgraph_msgs visualization_msgs)
if(NOT ROSCPP_FOUND)
  message(FATAL_ERROR "clothmpc needs roscpp and the ROS 1 messages (Debian ros-core-dev, "
    "libgeometry-msgs-dev, libsensor-msgs-dev, libvisualization-msgs-dev): run tools/setup")
endif()

# gencpp runs under Debian's python3 (python3-gencpp, python3-genmsg), not whatever python3
# comes first on PATH.
find_program(CLOTHMPC_ROS_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
find_file(CLOTHMPC_GEN_CPP gen_cpp.py PATHS /usr/lib/gencpp NO_DEFAULT_PATH)
find_path(CLOTHMPC_GENCPP_TEMPLATES msg.h.template PATHS /usr/share/gencpp NO_DEFAULT_PATH)
find_path(CLOTHMPC_STD_MSGS_DIR Header.msg PATHS /usr/share/std_msgs/msg NO_DEFAULT_PATH)
find_path(CLOTHMPC_GEOMETRY_MSGS_DIR PoseStamped.msg PATHS /usr/share/geometry_msgs/msg NO_DEFAULT_PATH)
if(NOT CLOTHMPC_ROS_PYTHON OR NOT CLOTHMPC_GEN_CPP OR NOT CLOTHMPC_GENCPP_TEMPLATES OR
   NOT CLOTHMPC_STD_MSGS_DIR OR NOT CLOTHMPC_GEOMETRY_MSGS_DIR)
  message(FATAL_ERROR "clothmpc generates its ROS message headers with gencpp (Debian "
    "python3-gencpp, python3-genmsg, ros-std-msgs, ros-geometry-msgs): run tools/setup")
endif()

set(gen_dir "${CMAKE_CURRENT_BINARY_DIR}/gen/include")
set(msg_dir "${CMAKE_CURRENT_SOURCE_DIR}/msg")
set(generated "")
foreach(msg IN ITEMS cloth_segmentation_msgs/ClothMesh mpc_vision/SOMstate cartesian_msgs/CartesianCommand
                    clothmpc_msgs/SimStep)
  get_filename_component(pkg "${msg}" DIRECTORY)
  get_filename_component(type "${msg}" NAME)
  set(out "${gen_dir}/${pkg}/${type}.h")
  add_custom_command(OUTPUT "${out}"
    COMMAND "${CLOTHMPC_ROS_PYTHON}" "${CLOTHMPC_GEN_CPP}" "${msg_dir}/${msg}.msg" -p ${pkg}
      -o "${gen_dir}/${pkg}" -e "${CLOTHMPC_GENCPP_TEMPLATES}"
      -I "${pkg}:${msg_dir}/${pkg}" -I "std_msgs:${CLOTHMPC_STD_MSGS_DIR}"
      -I "geometry_msgs:${CLOTHMPC_GEOMETRY_MSGS_DIR}"
    DEPENDS "${msg_dir}/${msg}.msg"
    COMMENT "gencpp ${msg}"
    VERBATIM)
  list(APPEND generated "${out}")
endforeach()
add_custom_target(clothmpc_ros_msgs_gen DEPENDS ${generated})

add_library(clothmpc_ros_msgs INTERFACE)
add_library(clothmpc::ros_msgs ALIAS clothmpc_ros_msgs)
add_dependencies(clothmpc_ros_msgs clothmpc_ros_msgs_gen)
target_include_directories(clothmpc_ros_msgs INTERFACE
  "${CMAKE_CURRENT_SOURCE_DIR}/include" "${gen_dir}")
target_link_libraries(clothmpc_ros_msgs INTERFACE PkgConfig::ROSCPP)
target_compile_features(clothmpc_ros_msgs INTERFACE cxx_std_17)
