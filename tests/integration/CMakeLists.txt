# The CLI end to end, on the shipped configs and the authors' data.
clothmpc_add_test(integration_cli_test SOURCES cli_test.cc cli_runner.cc
  LINK nlohmann_json::nlohmann_json LABELS integration)
add_dependencies(integration_cli_test clothmpc clothmpc_fixture_plugins clothmpc_solver_sleepy)
target_compile_definitions(integration_cli_test PRIVATE
  CLOTHMPC_BIN="$<TARGET_FILE:clothmpc>"
  CLOTHMPC_BAD_PLUGIN_DIR="${PROJECT_BINARY_DIR}/tests/fixtures/bad_plugins"
  CLOTHMPC_TEST_PLUGIN_DIR="${PROJECT_BINARY_DIR}/tests/fixtures/test_plugins")

clothmpc_add_test(integration_paper_test SOURCES paper_numbers_test.cc cli_runner.cc
  LINK nlohmann_json::nlohmann_json LABELS "integration;data_pack")
add_dependencies(integration_paper_test clothmpc)
target_compile_definitions(integration_paper_test PRIVATE CLOTHMPC_BIN="$<TARGET_FILE:clothmpc>")

clothmpc_add_test(integration_learnt_rewards_test SOURCES learnt_rewards_test.cc
  LINK clothmpc::runner clothmpc::recording clothmpc::common LABELS "integration;data_pack")
add_dependencies(integration_learnt_rewards_test clothmpc_model_linear_com)
