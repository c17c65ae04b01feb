# learn: episodic REPS (docs/method.md §4.1) and NLopt's derivative-free learners, generic over a
# parameter vector and a reward callback; rollouts on a thread pool, per-epoch CSV checkpoints.
clothmpc_add_package(learn SOURCES src/reps.cc src/reps_dual.cc src/checkpoint.cc
  src/thread_pool.cc src/nlopt_learner.cc src/controller_weights.cc
  PUBLIC Eigen3::Eigen Threads::Threads PRIVATE clothmpc::common NLopt::nlopt)
if(CLOTHMPC_BUILD_TESTS)
  clothmpc_add_test(learn_reps_test SOURCES tests/reps_test.cc
    LINK clothmpc::learn clothmpc::common LABELS learn)
  clothmpc_add_test(learn_controller_weights_test SOURCES tests/controller_weights_test.cc
    LINK clothmpc::learn clothmpc::common LABELS learn)
  clothmpc_add_test(learn_lut_weighted_mean_test SOURCES tests/lut_weighted_mean_test.cc
    LINK clothmpc::learn clothmpc::common LABELS "learn;data_pack")
endif()
if(CLOTHMPC_BUILD_TESTS)
  # `clothmpc learn model` end to end (tests/integration/learn_model_test.cc): a tiny run on
  # the authors' data, resume, bad input.
  clothmpc_add_test(integration_learn_model_test
    SOURCES ${PROJECT_SOURCE_DIR}/tests/integration/learn_model_test.cc
    LINK clothmpc_test_cli_runner nlohmann_json::nlohmann_json LABELS "learn;integration;data_pack")
  target_include_directories(integration_learn_model_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/integration)
  target_compile_definitions(integration_learn_model_test PRIVATE CLOTHMPC_BIN="$<TARGET_FILE:clothmpc>")
  # `clothmpc replay` (the reward check) validates the default observer, robot and sensor too.
  add_dependencies(integration_learn_model_test clothmpc clothmpc_model_linear_com clothmpc_observer_none
    clothmpc_robot_ideal clothmpc_sensor_ideal)
endif()
if(CLOTHMPC_BUILD_TESTS)
  # `clothmpc learn controller` end to end (tests/integration/learn_controller_test.cc): tiny
  # REPS and greedy runs on the linear loop, resume, failing rollouts, bad input, --all.
  clothmpc_add_test(integration_learn_controller_test
    SOURCES ${PROJECT_SOURCE_DIR}/tests/integration/learn_controller_test.cc
    LINK clothmpc_test_cli_runner nlohmann_json::nlohmann_json LABELS "learn;integration")
  target_include_directories(integration_learn_controller_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/integration)
  target_compile_definitions(integration_learn_controller_test PRIVATE CLOTHMPC_BIN="$<TARGET_FILE:clothmpc>")
  add_dependencies(integration_learn_controller_test clothmpc clothmpc_model_linear_com clothmpc_solver_sqp
    clothmpc_observer_none clothmpc_robot_ideal clothmpc_sensor_ideal)
endif()
