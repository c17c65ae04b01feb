clothmpc_add_test(loader_bad_plugins_test SOURCES bad_plugins_test.cc
  LINK clothmpc::loader clothmpc::common)
add_dependencies(loader_bad_plugins_test clothmpc_fixture_plugins)
target_compile_definitions(loader_bad_plugins_test PRIVATE
  CLOTHMPC_BAD_PLUGIN_DIR="${PROJECT_BINARY_DIR}/tests/fixtures/bad_plugins")
