# sim_vs_real: the authors' real closed-loop runs (the data pack's closed_loop/index.csv) against
# their simulated twins (`clothmpc sim-vs-real`, docs/recordings.md "Simulated against real"): both
# put in the same form, the tracking error of each the same way, clothmpc report's decomposition of
# both (host/report), the tables.
clothmpc_add_package(sim_vs_real SOURCES src/closed_loop_index.cc src/samples.cc src/compare.cc src/camera_check.cc
  PUBLIC nlohmann_json::nlohmann_json
  PRIVATE clothmpc::report clothmpc::runner clothmpc::reference clothmpc::recording clothmpc::config clothmpc::common Eigen3::Eigen)
if(CLOTHMPC_BUILD_TESTS)
  clothmpc_add_test(sim_vs_real_samples_test SOURCES tests/samples_test.cc
    LINK clothmpc_sim_vs_real clothmpc::report clothmpc::reference clothmpc::recording clothmpc::common LABELS sim_vs_real
    DATA_PACK "SeenBand[.]" "SeenAge[.]" "SeenWander[.]")
  target_include_directories(sim_vs_real_samples_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
endif()
