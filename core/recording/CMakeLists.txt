# recording: the canonical recording format, the import of the authors' pack (each processing
# step named and optional), and the open-loop metrics (RMSE, the authors' reward).
clothmpc_add_package(recording SOURCES src/recording.cc src/pack_import.cc src/metrics.cc
  PUBLIC clothmpc::mesh Eigen3::Eigen nlohmann_json::nlohmann_json PRIVATE clothmpc::common)
if(CLOTHMPC_BUILD_TESTS)
  clothmpc_add_test(recording_test SOURCES tests/recording_test.cc
    LINK clothmpc::recording clothmpc::common
    DATA_PACK "PackImport[.]CameraToWorldReproducesTheAuthorsOnlineStates" "PackImport[.]ProcessingResamplesTrimsAndPads")
endif()
