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

clothmpc_add_test(integration_scheme_test SOURCES scheme_test.cc cli_runner.cc
  LINK nlohmann_json::nlohmann_json LABELS "integration;scheme")
add_dependencies(integration_scheme_test clothmpc)
target_compile_definitions(integration_scheme_test PRIVATE CLOTHMPC_BIN="$<TARGET_FILE:clothmpc>")

# clothmpc report (the error decomposition of Sec. V-F): a synthetic run folder with closed
# forms; and the real pipeline on sim_lin_traj6 (data pack), the same source compiled with
# CLOTHMPC_REPORT_PIPELINE.
clothmpc_add_test(integration_report_test SOURCES report_test.cc cli_runner.cc
  LINK nlohmann_json::nlohmann_json Eigen3::Eigen LABELS "integration;report")
add_dependencies(integration_report_test clothmpc)
target_compile_definitions(integration_report_test PRIVATE CLOTHMPC_BIN="$<TARGET_FILE:clothmpc>")
clothmpc_add_test(integration_report_pipeline_test SOURCES report_test.cc cli_runner.cc
  LINK nlohmann_json::nlohmann_json Eigen3::Eigen LABELS "integration;report;data_pack")
add_dependencies(integration_report_pipeline_test clothmpc clothmpc_model_linear_com clothmpc_solver_ipopt
  clothmpc_observer_none clothmpc_robot_ideal clothmpc_sensor_ideal)
target_compile_definitions(integration_report_pipeline_test PRIVATE CLOTHMPC_BIN="$<TARGET_FILE:clothmpc>"
  CLOTHMPC_REPORT_PIPELINE=1)

# clothmpc sweep: matrices, run hashes, failure records, kill-and-resume (short runs on sim_lin).
clothmpc_add_test(integration_sweep_test SOURCES sweep_test.cc cli_runner.cc
  LINK nlohmann_json::nlohmann_json LABELS "integration;sweep")
add_dependencies(integration_sweep_test clothmpc clothmpc_fixture_plugins clothmpc_solver_sleepy
  clothmpc_model_linear_com clothmpc_solver_ipopt clothmpc_solver_sqp clothmpc_observer_none
  clothmpc_robot_ideal clothmpc_sensor_ideal)
target_compile_definitions(integration_sweep_test PRIVATE
  CLOTHMPC_BIN="$<TARGET_FILE:clothmpc>"
  CLOTHMPC_BAD_PLUGIN_DIR="${PROJECT_BINARY_DIR}/tests/fixtures/bad_plugins"
  CLOTHMPC_TEST_PLUGIN_DIR="${PROJECT_BINARY_DIR}/tests/fixtures/test_plugins")

# clothmpc plot: a tiny sweep drawn (numbers against results.csv), gaps, pinned bad-input lines,
# and every shipped ablation matrix (configs/paper/*_matrix.json) validated with a known figure.
clothmpc_add_test(integration_plot_test SOURCES plot_test.cc cli_runner.cc
  LINK nlohmann_json::nlohmann_json LABELS "integration;plot;sweep")
add_dependencies(integration_plot_test clothmpc clothmpc_model_linear_com clothmpc_solver_ipopt clothmpc_solver_sqp
  clothmpc_solver_nlopt clothmpc_observer_none clothmpc_observer_bsom clothmpc_observer_ema clothmpc_observer_sma
  clothmpc_observer_wma clothmpc_robot_ideal clothmpc_robot_wam_sim clothmpc_sensor_ideal clothmpc_sensor_rgbd_sim
  clothmpc_model_fem_som)
target_compile_definitions(integration_plot_test PRIVATE CLOTHMPC_BIN="$<TARGET_FILE:clothmpc>")

# clothmpc sweep --backend slurm: a one-node Slurm cluster (slurm-wlm, munge) started inside each
# test; the job array's files against the local backend's, failures, resume, --collect.
clothmpc_add_test(integration_sweep_slurm_test SOURCES sweep_slurm_test.cc cli_runner.cc
  LINK nlohmann_json::nlohmann_json LABELS "integration;sweep;slurm")
add_dependencies(integration_sweep_slurm_test clothmpc clothmpc_fixture_plugins clothmpc_solver_sleepy
  clothmpc_model_linear_com clothmpc_solver_sqp clothmpc_observer_none clothmpc_robot_ideal clothmpc_sensor_ideal)
target_compile_definitions(integration_sweep_slurm_test PRIVATE
  CLOTHMPC_BIN="$<TARGET_FILE:clothmpc>"
  CLOTHMPC_BAD_PLUGIN_DIR="${PROJECT_BINARY_DIR}/tests/fixtures/bad_plugins"
  CLOTHMPC_TEST_PLUGIN_DIR="${PROJECT_BINARY_DIR}/tests/fixtures/test_plugins")

# clothmpc replay-closed-loop: the controller and B-SOM on one of the authors' real closed-loop runs.
clothmpc_add_test(integration_replay_closed_loop_test SOURCES replay_closed_loop_test.cc cli_runner.cc
  LINK nlohmann_json::nlohmann_json LABELS "integration;data_pack")
add_dependencies(integration_replay_closed_loop_test clothmpc clothmpc_model_linear_com clothmpc_solver_sqp
  clothmpc_solver_ipopt clothmpc_observer_bsom clothmpc_robot_ideal clothmpc_sensor_ideal)
target_compile_definitions(integration_replay_closed_loop_test PRIVATE CLOTHMPC_BIN="$<TARGET_FILE:clothmpc>")

# Effects (effect/* plug-ins wrapped around models): clothmpc run / replay / learn model with
# effects on the linear and the FEM SOM; zero effects bit-identical, exact delay shifts, bad entries.
clothmpc_add_test(integration_effects_test SOURCES effects_test.cc cli_runner.cc
  LINK clothmpc::runner clothmpc::recording clothmpc::mesh nlohmann_json::nlohmann_json
  LABELS "effects;integration")
add_dependencies(integration_effects_test clothmpc clothmpc_model_linear_com clothmpc_model_fem_som
  clothmpc_solver_sqp clothmpc_observer_none clothmpc_observer_bsom clothmpc_robot_ideal clothmpc_sensor_ideal
  clothmpc_effect_drag clothmpc_effect_wind clothmpc_effect_actuation_delay
  clothmpc_effect_sensor_latency clothmpc_effect_hem_mass clothmpc_effect_bending clothmpc_effect_shear
  clothmpc_effect_sag_offset clothmpc_effect_gripper_compliance)
target_compile_definitions(integration_effects_test PRIVATE CLOTHMPC_BIN="$<TARGET_FILE:clothmpc>")
