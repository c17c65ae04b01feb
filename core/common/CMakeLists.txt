# common: error classes, atomic file output, numeric CSV input, data-pack lookup.
clothmpc_add_package(common SOURCES src/atomic_file.cc src/base64.cc src/csv.cc src/error.cc src/input_file.cc src/interrupt.cc src/paths.cc)
if(CLOTHMPC_BUILD_TESTS)
  clothmpc_add_test(common_test SOURCES tests/common_test.cc LINK clothmpc::common)
endif()
install(DIRECTORY include/ DESTINATION include)
target_compile_definitions(clothmpc_common PRIVATE
  CLOTHMPC_COMPILED_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
