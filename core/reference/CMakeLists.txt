# reference: the project's trajectory format, the authors' CSV pairs, the reference window.
clothmpc_add_package(reference SOURCES src/trajectory.cc
  PUBLIC Eigen3::Eigen PRIVATE clothmpc::common nlohmann_json::nlohmann_json)
if(CLOTHMPC_BUILD_TESTS)
  clothmpc_add_test(reference_test SOURCES tests/reference_test.cc
    LINK clothmpc::reference clothmpc::common DATA_PACK "ShippedTrajectory[.]MatchesTheAuthorsCsv")
endif()
