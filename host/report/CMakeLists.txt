# report: the error decomposition of the paper's Sec. V-F over one run folder (`clothmpc report`,
# docs/cli.md): DecomposeRun returns it as a struct; ToJson, ToMarkdown and ToText render it
# (report.json, report.md, the printed tables). The run's settings are runner::ReadRunRecord's.
clothmpc_add_package(report SOURCES src/run_folder.cc src/decompose.cc src/render.cc
  PUBLIC nlohmann_json::nlohmann_json Eigen3::Eigen
  PRIVATE clothmpc::runner clothmpc::common clothmpc::mesh)
if(CLOTHMPC_BUILD_TESTS)
  clothmpc_add_test(report_decomposition_test SOURCES tests/decomposition_test.cc
    LINK clothmpc::report clothmpc::runner clothmpc::common LABELS report)
endif()
