# Cross-package tests: loader fixtures, conformance (every plug-in of a kind x shared
# problems), integration (the CLI end to end). Each subfolder with a CMakeLists.txt is a member;
# tests/third_party_plugin is an out-of-tree project built by its own test; tests/support (the
# test-only helpers that plug-in tests link) is added by the root CMakeLists.txt before them.
set(CLOTHMPC_SKIP_TESTS "" CACHE STRING "Test folders (e.g. conformance) not to build")
file(GLOB test_manifests CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*/CMakeLists.txt")
foreach(manifest IN LISTS test_manifests)
  get_filename_component(test_dir "${manifest}" DIRECTORY)
  get_filename_component(test_name "${test_dir}" NAME)
  if(NOT test_name STREQUAL "third_party_plugin" AND NOT test_name STREQUAL "support" AND NOT test_name IN_LIST CLOTHMPC_SKIP_TESTS)
    add_subdirectory("${test_dir}")
  endif()
endforeach()

# The out-of-tree plug-in: install, build it against the installed SDK, run the host with it.
add_test(NAME third_party_plugin
  COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/third_party_plugin/run_test.sh" "${PROJECT_BINARY_DIR}" "${PROJECT_SOURCE_DIR}")
set_tests_properties(third_party_plugin PROPERTIES LABELS "integration" TIMEOUT 600)
