# The observer plug-ins end to end through the clothmpc CLI (B-SOM with delayed 10 Hz vision,
# W_V = 0 against an open-loop B-SOM, the filter chain, filters as observers, config errors).
# Reuses the CLI runner of tests/integration.
clothmpc_add_test(observers_integration_test SOURCES observers_cli_test.cc
  LINK clothmpc_test_cli_runner nlohmann_json::nlohmann_json LABELS integration
  DATA_PACK "ObserversCli[.]BadValuesAreRejectedWithExit2AndNothingWritten")  # the B-SOM's model from the LUT
target_include_directories(observers_integration_test PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/../integration)
target_compile_definitions(observers_integration_test PRIVATE CLOTHMPC_BIN="$<TARGET_FILE:clothmpc>")
add_dependencies(observers_integration_test clothmpc clothmpc_observer_bsom clothmpc_observer_ema
  clothmpc_observer_sma clothmpc_observer_wma clothmpc_observer_none clothmpc_model_linear_com
  clothmpc_solver_ipopt clothmpc_robot_ideal clothmpc_sensor_ideal)
