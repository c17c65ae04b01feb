# config: loading with /extends and --set, provenance, schema validation with defaults.
clothmpc_add_package(config SOURCES src/config.cc src/schema.cc
  PUBLIC nlohmann_json::nlohmann_json PRIVATE clothmpc::common clothmpc::sdk)
if(CLOTHMPC_BUILD_TESTS)
  clothmpc_add_test(config_test SOURCES tests/config_test.cc LINK clothmpc::config clothmpc::common)
endif()
install(DIRECTORY include/ DESTINATION include)
