# clothmpc: model predictive control of robotic cloth manipulation.
# A workspace of small packages (core/*), the host (host/*) and plug-ins (plugins/*), each with
# its own CMakeLists.txt. Dependencies run one way: sdk <- core <- host; plug-ins see the SDK
# (and core/mesh, re-exported on purpose).
cmake_minimum_required(VERSION 3.25)
project(clothmpc VERSION 0.1.0 LANGUAGES C CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/bin")
# The host looks for plug-ins in ../lib/clothmpc/plugins relative to its binary, in the build
# tree exactly as in an installation.
set(CLOTHMPC_PLUGIN_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/lib/clothmpc/plugins")
set(CLOTHMPC_PLUGIN_INSTALL_DIR "lib/clothmpc/plugins")

option(CLOTHMPC_BUILD_TESTS "Build the test suite" ON)
option(CLOTHMPC_BUILD_BENCHMARKS "Build the Google Benchmark targets" ON)

# Every dependency is required: nothing is optional, nothing is skipped.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
find_package(NLopt REQUIRED)
if(CLOTHMPC_BUILD_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
endif()
if(CLOTHMPC_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

include(cmake/clothmpc_workspace.cmake)
include(cmake/clothmpc_plugin.cmake)
include(cmake/clothmpc_simd.cmake)

# Core packages, in dependency order.
add_subdirectory(core/sdk)
add_subdirectory(core/plugin_kit)
add_subdirectory(core/common)
add_subdirectory(core/config)
add_subdirectory(core/mesh)
add_subdirectory(core/reference)
add_subdirectory(core/mpc)
add_subdirectory(core/recording)
add_subdirectory(core/vision)
add_subdirectory(core/learn)
# ROS 1 (docs/ros.md): message headers, bag import and recording.
add_subdirectory(core/ros_msgs)
add_subdirectory(core/rosbag_io)
# Host.
add_subdirectory(host/loader)
add_subdirectory(host/runner)
add_subdirectory(host/diagnose)
add_subdirectory(host/report)
add_subdirectory(host/sweep)
add_subdirectory(host/learning)
add_subdirectory(host/sim_vs_real)
add_subdirectory(host/view)
add_subdirectory(host/app)
add_subdirectory(host/ros_sim)

if(CLOTHMPC_BUILD_TESTS)
  # The CLI runner of the end-to-end tests (tests/integration/cli_runner.h: runs the clothmpc
  # binary from the source folder), compiled once for the twenty test programs that use it.
  add_library(clothmpc_test_cli_runner STATIC tests/integration/cli_runner.cc)
  target_include_directories(clothmpc_test_cli_runner PUBLIC ${PROJECT_SOURCE_DIR}/tests/integration)
  target_link_libraries(clothmpc_test_cli_runner PUBLIC nlohmann_json::nlohmann_json GTest::gtest)
  target_compile_definitions(clothmpc_test_cli_runner PRIVATE
    CLOTHMPC_BIN="$<TARGET_FILE:clothmpc>" CLOTHMPC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  clothmpc_set_warnings(clothmpc_test_cli_runner)
  add_subdirectory(tests/support)
endif()

# Plug-ins: every folder plugins/<kind>_<name>/ is a member of the workspace.
file(GLOB plugin_manifests CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/plugins/*/CMakeLists.txt")
set(CLOTHMPC_SKIP_PLUGINS "" CACHE STRING "Plug-in folders (e.g. solver_nlopt) not to build")
foreach(manifest IN LISTS plugin_manifests)
  get_filename_component(plugin_dir "${manifest}" DIRECTORY)
  get_filename_component(plugin_folder "${plugin_dir}" NAME)
  if(NOT plugin_folder IN_LIST CLOTHMPC_SKIP_PLUGINS)
    add_subdirectory("${plugin_dir}")
  endif()
endforeach()
if(CLOTHMPC_BUILD_TESTS)
  add_subdirectory(tests)
endif()

# What tools/demo runs (docs/getting-started.md): the CLI and every shipped plug-in, without the
# tests, benchmarks and test-only plug-ins, so that a fresh machine reaches its first run sooner.
get_property(shipped_plugins GLOBAL PROPERTY CLOTHMPC_SHIPPED_PLUGINS)
add_custom_target(clothmpc_demo)
add_dependencies(clothmpc_demo clothmpc ${shipped_plugins})

# Installation: the SDK headers, the CMake package for third-party plug-ins, the host binary
# and every plug-in under lib/clothmpc/plugins.
include(CMakePackageConfigHelpers)
install(EXPORT clothmpcTargets NAMESPACE clothmpc:: DESTINATION lib/cmake/clothmpc)
configure_package_config_file(cmake/clothmpcConfig.cmake.in
  "${PROJECT_BINARY_DIR}/clothmpcConfig.cmake" INSTALL_DESTINATION lib/cmake/clothmpc)
write_basic_package_version_file("${PROJECT_BINARY_DIR}/clothmpcConfigVersion.cmake"
  COMPATIBILITY SameMajorVersion)
install(FILES "${PROJECT_BINARY_DIR}/clothmpcConfig.cmake"
  "${PROJECT_BINARY_DIR}/clothmpcConfigVersion.cmake" cmake/clothmpc_plugin.cmake
  DESTINATION lib/cmake/clothmpc)
install(DIRECTORY configs/ DESTINATION share/clothmpc/configs)
