# learning: the learning orchestration (`clothmpc learn`, docs/learning.md): model identification
# from recordings (REPS or NLopt over open-loop rollouts, docs/method.md §4.2) and the whole LUT
# with its report; controller learning in closed-loop simulation (§4.3), each rollout a
# `clothmpc run` child process, and the report beside the authors' learned weights.
clothmpc_add_package(learning SOURCES src/util.cc src/model_problem.cc src/model_learn.cc src/model_lut.cc
  src/controller_problem.cc src/controller_learn.cc src/controller_all.cc
  PUBLIC nlohmann_json::nlohmann_json
  PRIVATE clothmpc::runner clothmpc::learn clothmpc::recording clothmpc::loader clothmpc::config clothmpc::common
  Threads::Threads)
if(CLOTHMPC_BUILD_TESTS)
  clothmpc_add_test(learning_util_test SOURCES tests/util_test.cc
    LINK clothmpc_learning clothmpc::config clothmpc::common LABELS learning)
  target_include_directories(learning_util_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  # The problems read from the learning configs (the model's and the controller's), no rollout.
  clothmpc_add_test(learning_problem_test SOURCES tests/problem_test.cc
    LINK clothmpc_learning clothmpc::runner clothmpc::learn clothmpc::recording clothmpc::loader clothmpc::config
    clothmpc::common LABELS learning)
  target_include_directories(learning_problem_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
endif()
