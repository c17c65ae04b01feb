# diagnose: the discrepancy workflow (`clothmpc diagnose` and `clothmpc synth`, docs/discrepancy.md):
# align the recordings and split them into fitting and held-out windows, locate where model and
# measurement disagree, name the missing effect from a library of effect plug-ins (fit, held-out
# score, significance), add it to the config, report; and synthetic recordings with hidden effects.
clothmpc_add_package(diagnose SOURCES src/dataset.cc src/locate.cc src/candidates.cc src/stats.cc
  src/name.cc src/decide.cc src/magnitude.cc src/stability.cc src/report.cc src/synth.cc
  PUBLIC clothmpc::runner clothmpc::recording clothmpc::mesh nlohmann_json::nlohmann_json
  PRIVATE clothmpc::learn clothmpc::common clothmpc::vision clothmpc::config)
if(CLOTHMPC_BUILD_TESTS)
  clothmpc_add_test(diagnose_stats_test SOURCES tests/stats_test.cc
    LINK clothmpc::diagnose clothmpc::common LABELS diagnose)
  clothmpc_add_test(diagnose_dataset_test SOURCES tests/dataset_test.cc
    LINK clothmpc::diagnose clothmpc::common LABELS diagnose)
endif()
