# view: `clothmpc view`, a run, recording or diagnosis as one self-contained HTML page with a 3D
# replay of the cloth (docs/viewer.md), and the replay of a run onto RViz's topics. The page
# (resources/view.html) and Debian's three.js (libjs-three) are compiled in as resources, so the
# binary writes the page offline and without reading any file of its own at run time.
find_file(CLOTHMPC_THREE_JS three.min.js PATHS /usr/share/javascript/three NO_DEFAULT_PATH)
if(NOT CLOTHMPC_THREE_JS)
  message(FATAL_ERROR "clothmpc view inlines three.js from Debian's libjs-three "
    "(/usr/share/javascript/three/three.min.js): run tools/setup")
endif()
set(embedded "")
foreach(resource IN ITEMS "page:${CMAKE_CURRENT_SOURCE_DIR}/resources/view.html" "three:${CLOTHMPC_THREE_JS}")
  string(REPLACE ":" ";" parts "${resource}")
  list(GET parts 0 name)
  list(GET parts 1 input)
  set(out "${CMAKE_CURRENT_BINARY_DIR}/generated/embedded_${name}.cc")
  add_custom_command(OUTPUT "${out}"
    COMMAND ${CMAKE_COMMAND} -DINPUT=${input} -DOUTPUT=${out} -DSYMBOL=kEmbedded_${name}
      -P "${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed.cmake"
    DEPENDS "${input}" "${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed.cmake"
    COMMENT "embedding ${input}" VERBATIM)
  list(APPEND embedded "${out}")
endforeach()
clothmpc_add_package(view SOURCES src/run_data.cc src/other_data.cc src/page.cc src/ros_player.cc src/run_markers.cc ${embedded}
  PUBLIC nlohmann_json::nlohmann_json clothmpc::runner clothmpc::reference
  PRIVATE clothmpc::recording clothmpc::common clothmpc::ros_msgs)
target_include_directories(clothmpc_view PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
if(CLOTHMPC_BUILD_TESTS)
  clothmpc_add_test(view_data_test SOURCES tests/view_data_test.cc
    LINK clothmpc::view clothmpc::runner clothmpc::common LABELS view)
  # The RViz markers on a loopback master (tests/ros_support): the run player and the simulator node.
  clothmpc_add_test(view_ros_markers_test SOURCES tests/ros_markers_test.cc
    LINK clothmpc::runner clothmpc::ros_msgs clothmpc::common LABELS "view;ros")
  target_include_directories(view_ros_markers_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/ros_support)
  target_compile_definitions(view_ros_markers_test PRIVATE CLOTHMPC_BIN="$<TARGET_FILE:clothmpc>"
    CLOTHMPC_SIM_NODE="$<TARGET_FILE:clothmpc_wam_sim_node>")
  add_dependencies(view_ros_markers_test clothmpc clothmpc_wam_sim_node)
  # The page in a real browser: Debian's chromium, headless, software WebGL (tools/setup
  # installs it; without it the test fails, it does not skip).
  find_program(CLOTHMPC_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
  add_test(NAME view_browser_test
    COMMAND ${CLOTHMPC_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/tests/browser_test.py
      --clothmpc $<TARGET_FILE:clothmpc> --source ${PROJECT_SOURCE_DIR} --work ${CMAKE_CURRENT_BINARY_DIR}/browser_test)
  set_tests_properties(view_browser_test PROPERTIES LABELS "view;chromium" TIMEOUT 300)
endif()
