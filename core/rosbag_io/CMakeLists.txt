# rosbag_io: ROS 1 bags of the authors' kind (data pack README §4). Reads any topic by the
# definitions the bag embeds (so the authors' unpublished messages read by field name), imports
# a run into the canonical recording (core/recording, with the authors' recipe for a raw mesh) and
# writes a run with the same topics (`/output/rosbag`). librosbag_storage comes from Debian; its
# pkg-config file requires a "pluginlib" module that Debian's pluginlib-dev (the ROS 2 layout)
# does not install, so the library and the include folders it needs are found directly.
find_library(CLOTHMPC_ROSBAG_STORAGE_LIB rosbag_storage)
find_library(CLOTHMPC_ROSLZ4_LIB roslz4)
find_library(CLOTHMPC_CONSOLE_BRIDGE_LIB console_bridge)
find_library(CLOTHMPC_CLASS_LOADER_LIB class_loader)
find_path(CLOTHMPC_ROSBAG_INCLUDE rosbag/bag.h)
set(rosbag_header_dirs "")
foreach(pkg IN ITEMS pluginlib class_loader rcutils rcpputils ament_index_cpp)
  find_path(CLOTHMPC_${pkg}_INCLUDE ${pkg} PATHS /usr/include/${pkg} NO_DEFAULT_PATH)
  if(NOT CLOTHMPC_${pkg}_INCLUDE)
    message(FATAL_ERROR "rosbag's headers need ${pkg} (Debian pluginlib-dev, libclass-loader-dev, "
      "librcutils-dev, librcpputils-dev, libament-index-cpp-dev): run tools/setup")
  endif()
  list(APPEND rosbag_header_dirs "${CLOTHMPC_${pkg}_INCLUDE}")
endforeach()
if(NOT CLOTHMPC_ROSBAG_STORAGE_LIB OR NOT CLOTHMPC_ROSLZ4_LIB OR NOT CLOTHMPC_CONSOLE_BRIDGE_LIB OR
   NOT CLOTHMPC_CLASS_LOADER_LIB OR NOT CLOTHMPC_ROSBAG_INCLUDE)
  message(FATAL_ERROR "clothmpc reads and writes ROS 1 bags with Debian's librosbag-storage-dev: run tools/setup")
endif()

clothmpc_add_package(rosbag_io SOURCES src/message_decoder.cc src/bag.cc src/closed_loop_csv.cc
  PUBLIC clothmpc::recording Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE clothmpc::ros_msgs clothmpc::mesh clothmpc::common
    ${CLOTHMPC_ROSBAG_STORAGE_LIB} ${CLOTHMPC_ROSLZ4_LIB} ${CLOTHMPC_CONSOLE_BRIDGE_LIB}
    ${CLOTHMPC_CLASS_LOADER_LIB})
target_include_directories(clothmpc_rosbag_io SYSTEM PRIVATE ${rosbag_header_dirs})

if(CLOTHMPC_BUILD_TESTS)
  clothmpc_add_test(rosbag_io_test SOURCES tests/message_decoder_test.cc
    LINK clothmpc::rosbag_io clothmpc::common clothmpc::ros_msgs LABELS ros)
endif()
