# The end-to-end tests' temporary folders: removed when a test process passed, kept when it failed
# (the probe is a gtest program of its own, since that is decided at its exit).
add_executable(fresh_dir_probe fresh_dir_probe.cc)
target_link_libraries(fresh_dir_probe PRIVATE clothmpc_test_cli_runner GTest::gtest)
set_target_properties(fresh_dir_probe PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/tests")
clothmpc_set_warnings(fresh_dir_probe)
clothmpc_add_test(fresh_dir_test SOURCES fresh_dir_test.cc LINK clothmpc_test_cli_runner LABELS integration)
add_dependencies(fresh_dir_test fresh_dir_probe)
target_compile_definitions(fresh_dir_test PRIVATE CLOTHMPC_FRESH_DIR_PROBE="$<TARGET_FILE:fresh_dir_probe>")

# The CLI end to end, on the shipped configs and the authors' data.
clothmpc_add_test(integration_cli_test SOURCES cli_test.cc
  LINK clothmpc_test_cli_runner nlohmann_json::nlohmann_json LABELS integration
  DATA_PACK "Cli[.]ImportAndReplayARealRecording" "Cli[.]ImportThePackSessionsFindsItsElevenRecordingsAndSkipsTheCalibration")
add_dependencies(integration_cli_test clothmpc clothmpc_fixture_plugins clothmpc_solver_sleepy)
target_compile_definitions(integration_cli_test PRIVATE
  CLOTHMPC_BIN="$<TARGET_FILE:clothmpc>"
  CLOTHMPC_BAD_PLUGIN_DIR="${PROJECT_BINARY_DIR}/tests/fixtures/bad_plugins"
  CLOTHMPC_TEST_PLUGIN_DIR="${PROJECT_BINARY_DIR}/tests/fixtures/test_plugins")

clothmpc_add_test(integration_paper_test SOURCES paper_numbers_test.cc
  LINK clothmpc_test_cli_runner nlohmann_json::nlohmann_json LABELS "integration;data_pack")
add_dependencies(integration_paper_test clothmpc)
target_compile_definitions(integration_paper_test PRIVATE CLOTHMPC_BIN="$<TARGET_FILE:clothmpc>")

clothmpc_add_test(integration_learnt_rewards_test SOURCES learnt_rewards_test.cc
  LINK clothmpc::runner clothmpc::recording clothmpc::common LABELS "integration;data_pack")
add_dependencies(integration_learnt_rewards_test clothmpc_model_linear_com)

clothmpc_add_test(integration_scheme_test SOURCES scheme_test.cc
  LINK clothmpc_test_cli_runner nlohmann_json::nlohmann_json LABELS "integration;scheme")
add_dependencies(integration_scheme_test clothmpc)
target_compile_definitions(integration_scheme_test PRIVATE CLOTHMPC_BIN="$<TARGET_FILE:clothmpc>")

# clothmpc report (the error decomposition of Sec. V-F): a synthetic run folder with closed
# forms; and the real pipeline on sim_lin_traj6 (data pack), the same source compiled with
# CLOTHMPC_REPORT_PIPELINE.
clothmpc_add_test(integration_report_test SOURCES report_test.cc
  LINK clothmpc_test_cli_runner nlohmann_json::nlohmann_json Eigen3::Eigen LABELS "integration;report")
# The synthetic run's config is the default scheme's, resolved by `clothmpc validate`.
add_dependencies(integration_report_test clothmpc clothmpc_model_linear_com clothmpc_model_fem_som clothmpc_solver_sqp
  clothmpc_observer_bsom clothmpc_observer_ema clothmpc_robot_wam_sim clothmpc_sensor_rgbd_sim)
target_compile_definitions(integration_report_test PRIVATE CLOTHMPC_BIN="$<TARGET_FILE:clothmpc>")
clothmpc_add_test(integration_report_pipeline_test SOURCES report_test.cc
  LINK clothmpc_test_cli_runner nlohmann_json::nlohmann_json Eigen3::Eigen LABELS "integration;report;data_pack")
add_dependencies(integration_report_pipeline_test clothmpc clothmpc_model_linear_com clothmpc_solver_ipopt
  clothmpc_observer_none clothmpc_robot_ideal clothmpc_sensor_ideal)
target_compile_definitions(integration_report_pipeline_test PRIVATE CLOTHMPC_BIN="$<TARGET_FILE:clothmpc>"
  CLOTHMPC_REPORT_PIPELINE=1)

# clothmpc sweep: matrices, run hashes, failure records, kill-and-resume (short runs on sim_lin).
clothmpc_add_test(integration_sweep_test SOURCES sweep_test.cc
  LINK clothmpc_test_cli_runner nlohmann_json::nlohmann_json LABELS "integration;sweep")
add_dependencies(integration_sweep_test clothmpc clothmpc_fixture_plugins clothmpc_solver_sleepy
  clothmpc_model_linear_com clothmpc_solver_ipopt clothmpc_solver_sqp clothmpc_observer_none
  clothmpc_robot_ideal clothmpc_sensor_ideal)
target_compile_definitions(integration_sweep_test PRIVATE
  CLOTHMPC_BIN="$<TARGET_FILE:clothmpc>"
  CLOTHMPC_BAD_PLUGIN_DIR="${PROJECT_BINARY_DIR}/tests/fixtures/bad_plugins"
  CLOTHMPC_TEST_PLUGIN_DIR="${PROJECT_BINARY_DIR}/tests/fixtures/test_plugins")

# clothmpc plot: a tiny sweep drawn (numbers against results.csv), gaps, pinned bad-input lines,
# and every shipped ablation matrix (configs/paper/*_matrix.json) validated with a known figure.
clothmpc_add_test(integration_plot_test SOURCES plot_test.cc
  LINK clothmpc_test_cli_runner nlohmann_json::nlohmann_json LABELS "integration;plot;sweep"
  DATA_PACK "PlotMatrices[.]ShippedMatricesValidateAndNameAKnownFigure")
add_dependencies(integration_plot_test clothmpc clothmpc_model_linear_com clothmpc_solver_ipopt clothmpc_solver_sqp
  clothmpc_solver_nlopt clothmpc_observer_none clothmpc_observer_bsom clothmpc_observer_ema clothmpc_observer_sma
  clothmpc_observer_wma clothmpc_robot_ideal clothmpc_robot_wam_sim clothmpc_sensor_ideal clothmpc_sensor_rgbd_sim
  clothmpc_model_fem_som)
target_compile_definitions(integration_plot_test PRIVATE CLOTHMPC_BIN="$<TARGET_FILE:clothmpc>")

# clothmpc sweep --backend slurm: a one-node Slurm cluster (slurm-wlm, munge) started inside each
# test; the job array's files against the local backend's, failures, resume, --collect.
clothmpc_add_test(integration_sweep_slurm_test SOURCES sweep_slurm_test.cc
  LINK clothmpc_test_cli_runner nlohmann_json::nlohmann_json LABELS "integration;sweep;slurm")
add_dependencies(integration_sweep_slurm_test clothmpc clothmpc_fixture_plugins clothmpc_solver_sleepy
  clothmpc_model_linear_com clothmpc_solver_sqp clothmpc_observer_none clothmpc_robot_ideal clothmpc_sensor_ideal)
target_compile_definitions(integration_sweep_slurm_test PRIVATE
  CLOTHMPC_BIN="$<TARGET_FILE:clothmpc>"
  CLOTHMPC_BAD_PLUGIN_DIR="${PROJECT_BINARY_DIR}/tests/fixtures/bad_plugins"
  CLOTHMPC_TEST_PLUGIN_DIR="${PROJECT_BINARY_DIR}/tests/fixtures/test_plugins")

# clothmpc replay-closed-loop: the controller and B-SOM on one of the authors' real closed-loop runs.
clothmpc_add_test(integration_replay_closed_loop_test SOURCES replay_closed_loop_test.cc
  LINK clothmpc_test_cli_runner nlohmann_json::nlohmann_json LABELS "integration;reliability"
  DATA_PACK "ReplayClosedLoop[.]TheControllerOnARealRun" "ReplayClosedLoop[.]APackRunWrittenAsABag")
add_dependencies(integration_replay_closed_loop_test clothmpc clothmpc_model_linear_com clothmpc_solver_sqp
  clothmpc_solver_ipopt clothmpc_observer_bsom clothmpc_robot_ideal clothmpc_sensor_ideal
  clothmpc_model_fem_som clothmpc_robot_wam_sim clothmpc_sensor_rgbd_sim clothmpc_observer_ema)
target_compile_definitions(integration_replay_closed_loop_test PRIVATE CLOTHMPC_BIN="$<TARGET_FILE:clothmpc>")

# clothmpc sim-vs-real: the simulated scheme run as the shortest real closed-loop run, both
# tracking errors the same way (the real one against the pack's naive_KPI1_m), resume, bad input.
clothmpc_add_test(integration_sim_vs_real_test SOURCES sim_vs_real_test.cc
  LINK clothmpc_test_cli_runner nlohmann_json::nlohmann_json LABELS "integration;sim_vs_real"
  DATA_PACK "SimVsReal[.]OneRealRun" "SimVsReal[.]AnUnknownRun" "SimVsReal[.]AnotherSensor" "CameraCheck[.]ThePacks")
add_dependencies(integration_sim_vs_real_test clothmpc clothmpc_model_linear_com clothmpc_model_fem_som clothmpc_model_bullet_som
  clothmpc_solver_sqp clothmpc_observer_bsom clothmpc_observer_ema clothmpc_robot_wam_sim clothmpc_sensor_rgbd_sim clothmpc_sensor_ideal)
target_compile_definitions(integration_sim_vs_real_test PRIVATE CLOTHMPC_BIN="$<TARGET_FILE:clothmpc>")

# Effects (effect/* plug-ins wrapped around models): clothmpc run / replay / learn model with
# effects on the linear and the FEM SOM; zero effects bit-identical, exact delay shifts, bad entries.
clothmpc_add_test(integration_effects_test SOURCES effects_test.cc
  LINK clothmpc_test_cli_runner clothmpc::runner clothmpc::recording clothmpc::mesh nlohmann_json::nlohmann_json
  LABELS "effects;integration")
add_dependencies(integration_effects_test clothmpc clothmpc_model_linear_com clothmpc_model_fem_som clothmpc_solver_ipopt
  clothmpc_solver_sqp clothmpc_observer_none clothmpc_observer_bsom clothmpc_robot_ideal clothmpc_sensor_ideal
  clothmpc_effect_drag clothmpc_effect_wind clothmpc_effect_actuation_delay
  clothmpc_effect_sensor_latency clothmpc_effect_hem_mass clothmpc_effect_bending clothmpc_effect_shear
  clothmpc_effect_sag_offset clothmpc_effect_gripper_compliance)
target_compile_definitions(integration_effects_test PRIVATE CLOTHMPC_BIN="$<TARGET_FILE:clothmpc>")

# ROS 1 (docs/ros.md): the loop closed across processes (a master on
# loopback, clothmpc_wam_sim_node, clothmpc run with robot/wam_ros + sensor/ros_mesh) against
# the in-process run; the watchdog end to end; bags written by a run and in the authors' layout
# imported back (tests/ros_support: the master, the child processes).
clothmpc_add_test(integration_ros_test SOURCES ros_test.cc
  LINK clothmpc_test_cli_runner clothmpc::rosbag_io clothmpc::ros_msgs nlohmann_json::nlohmann_json
  LABELS "integration;ros")
target_include_directories(integration_ros_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/ros_support)
add_dependencies(integration_ros_test clothmpc clothmpc_wam_sim_node clothmpc_robot_wam_ros
  clothmpc_sensor_ros_mesh clothmpc_robot_wam_sim clothmpc_sensor_rgbd_sim clothmpc_model_fem_som
  clothmpc_model_linear_com clothmpc_solver_sqp clothmpc_observer_bsom clothmpc_observer_ema)
target_compile_definitions(integration_ros_test PRIVATE CLOTHMPC_BIN="$<TARGET_FILE:clothmpc>"
  CLOTHMPC_SIM_NODE_BIN="$<TARGET_FILE:clothmpc_wam_sim_node>")

clothmpc_add_test(integration_rosbag_test SOURCES rosbag_test.cc
  LINK clothmpc_test_cli_runner clothmpc::rosbag_io clothmpc::recording clothmpc::vision clothmpc::mesh nlohmann_json::nlohmann_json
  LABELS "integration;ros"
  DATA_PACK "RosBag[.]AuthorsClosedLoopLayoutImports" "RosBag[.]ClosedLoopImportResampledAtTheRunsStep"
            "RosBag[.]VisionChainAgreesWithTheAuthorsRecipeOnTheirRawMeshes")
add_dependencies(integration_rosbag_test clothmpc clothmpc_robot_wam_sim clothmpc_sensor_rgbd_sim
  clothmpc_model_fem_som clothmpc_model_linear_com clothmpc_solver_sqp clothmpc_observer_bsom
  clothmpc_observer_ema)
target_compile_definitions(integration_rosbag_test PRIVATE CLOTHMPC_BIN="$<TARGET_FILE:clothmpc>")
# The real-time runs and the watchdog measure wall-clock behaviour: not beside another test.
set(ros_serial_script "${CMAKE_CURRENT_BINARY_DIR}/integration_ros_test_serial.cmake")
file(WRITE "${ros_serial_script}"
  "foreach(t IN LISTS integration_ros_test_TESTS)\n"
  "  if(t MATCHES \"Realtime|RunStops|ASignalStops\")\n"
  "    set_tests_properties(\"\${t}\" PROPERTIES RUN_SERIAL TRUE)\n"
  "  endif()\n"
  "  if(t MATCHES \"ASignalStops\")\n"
  "    set_tests_properties(\"\${t}\" PROPERTIES LABELS \"integration;ros;reliability\")\n"
  "  endif()\n"
  "endforeach()\n")
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${ros_serial_script}")

# Reliability (docs/reliability.md): hostile input through every loader, injected faults
# (tests/fixtures/test_plugins: solver/fault, model/fault, sensor/fault), kill-and-resume loops
# and a full disk.
foreach(t hostile_input resume bounded_input)
  # The kill loop of `learn model` learns on the data pack's n4_traj8_1.
  set(needs_pack "")
  if(t STREQUAL "resume")
    set(needs_pack DATA_PACK "KillAndResume[.]LearnModelKilledTwentyTimesEndsWithTheCleanResult")
  endif()
  clothmpc_add_test(integration_${t}_test SOURCES ${t}_test.cc
    LINK clothmpc_test_cli_runner nlohmann_json::nlohmann_json LABELS "integration;reliability" ${needs_pack})
  add_dependencies(integration_${t}_test clothmpc clothmpc_model_linear_com clothmpc_solver_sqp clothmpc_solver_ipopt
    clothmpc_observer_none clothmpc_robot_ideal clothmpc_sensor_ideal)
  target_compile_definitions(integration_${t}_test PRIVATE CLOTHMPC_BIN="$<TARGET_FILE:clothmpc>")
endforeach()

# Stop safely: real SIGINT / SIGTERM sent to `clothmpc run` on both clocks (the bag read back).
clothmpc_add_test(integration_interrupt_test SOURCES interrupt_test.cc
  LINK clothmpc_test_cli_runner clothmpc::rosbag_io clothmpc::ros_msgs nlohmann_json::nlohmann_json LABELS "integration;reliability")
add_dependencies(integration_interrupt_test clothmpc clothmpc_solver_sleepy clothmpc_model_linear_com
  clothmpc_observer_none clothmpc_robot_ideal clothmpc_robot_wam_sim clothmpc_sensor_ideal)
target_compile_definitions(integration_interrupt_test PRIVATE CLOTHMPC_BIN="$<TARGET_FILE:clothmpc>"
  CLOTHMPC_TEST_PLUGIN_DIR="${PROJECT_BINARY_DIR}/tests/fixtures/test_plugins")

clothmpc_add_test(integration_faults_test SOURCES faults_test.cc
  LINK clothmpc_test_cli_runner nlohmann_json::nlohmann_json LABELS "integration;reliability")
add_dependencies(integration_faults_test clothmpc clothmpc_solver_fault clothmpc_solver_sdk13 clothmpc_model_fault clothmpc_sensor_fault
  clothmpc_model_linear_com clothmpc_solver_sqp clothmpc_observer_none clothmpc_observer_bsom clothmpc_robot_ideal
  clothmpc_sensor_ideal)
target_compile_definitions(integration_faults_test PRIVATE CLOTHMPC_BIN="$<TARGET_FILE:clothmpc>"
  CLOTHMPC_TEST_PLUGIN_DIR="${PROJECT_BINARY_DIR}/tests/fixtures/test_plugins")

# clothmpc synth + diagnose (docs/discrepancy.md): the hidden-effect suite (every effect, FEM and Bullet SOM
# n 5, the simulated Kinect; clean and two-effect cases), bad input, the command drive.
clothmpc_add_test(integration_diagnose_test SOURCES diagnose_test.cc
  LINK clothmpc_test_cli_runner nlohmann_json::nlohmann_json LABELS "diagnose;integration")
# What every diagnose test runs: the CLI, both SOMs, the synth bench's parts and the library.
set(CLOTHMPC_DIAGNOSE_TEST_DEPENDS clothmpc clothmpc_model_fem_som clothmpc_model_bullet_som
  clothmpc_model_linear_com clothmpc_sensor_rgbd_sim clothmpc_sensor_ideal clothmpc_solver_sqp
  clothmpc_observer_none clothmpc_robot_ideal clothmpc_effect_drag clothmpc_effect_wind
  clothmpc_effect_actuation_delay clothmpc_effect_sensor_latency clothmpc_effect_hem_mass
  clothmpc_effect_bending clothmpc_effect_shear clothmpc_effect_sag_offset clothmpc_effect_gripper_compliance)
add_dependencies(integration_diagnose_test ${CLOTHMPC_DIAGNOSE_TEST_DEPENDS})
target_compile_definitions(integration_diagnose_test PRIVATE CLOTHMPC_BIN="$<TARGET_FILE:clothmpc>")

# Recordings with camera frame times (docs/discrepancy.md "Recordings with camera frame times") and the
# cross-model hidden-effect subset (docs/discrepancy.md "Across models"; the full set is bench_diagnose's).
clothmpc_add_test(integration_diagnose_irregular_test SOURCES diagnose_irregular_test.cc
  LINK clothmpc_test_cli_runner nlohmann_json::nlohmann_json LABELS "diagnose;integration")
add_dependencies(integration_diagnose_irregular_test ${CLOTHMPC_DIAGNOSE_TEST_DEPENDS})
target_compile_definitions(integration_diagnose_irregular_test PRIVATE CLOTHMPC_BIN="$<TARGET_FILE:clothmpc>")

clothmpc_add_test(integration_diagnose_cross_test SOURCES diagnose_cross_test.cc
  LINK clothmpc_test_cli_runner nlohmann_json::nlohmann_json LABELS "diagnose;integration;cross_model")
add_dependencies(integration_diagnose_cross_test ${CLOTHMPC_DIAGNOSE_TEST_DEPENDS} clothmpc_model_xpbd_cloth)
target_compile_definitions(integration_diagnose_cross_test PRIVATE CLOTHMPC_BIN="$<TARGET_FILE:clothmpc>"
  CLOTHMPC_TEST_PLUGIN_DIR="${PROJECT_BINARY_DIR}/tests/fixtures/test_plugins")

# Prediction at the MPC's horizon and the model ABI's set_state: recordings made in the test
# (a cloth moving rigidly with its grasp, the FEM SOM's own motion), no data pack.
clothmpc_add_test(integration_horizon_test SOURCES horizon_test.cc
  LINK clothmpc_test_cli_runner clothmpc::runner clothmpc::recording clothmpc::mesh clothmpc::common nlohmann_json::nlohmann_json
  LABELS "integration;horizon")
add_dependencies(integration_horizon_test clothmpc clothmpc_model_linear_com clothmpc_model_fem_som clothmpc_model_bullet_som
  clothmpc_effect_drag clothmpc_effect_sensor_latency clothmpc_effect_hem_mass clothmpc_model_old_sdk clothmpc_model_sdk13)
target_compile_definitions(integration_horizon_test PRIVATE CLOTHMPC_BIN="$<TARGET_FILE:clothmpc>"
  CLOTHMPC_TEST_PLUGIN_DIR="${PROJECT_BINARY_DIR}/tests/fixtures/test_plugins")

# tools/validation_table: synthetic sessions (clothmpc synth), the baseline and skill columns,
# the pooled rows, resuming, bad input; one pack recording with the Gaussian recipe.
clothmpc_add_test(integration_validation_table_test SOURCES validation_table_test.cc
  LINK clothmpc_test_cli_runner nlohmann_json::nlohmann_json LABELS "integration;validation"
  DATA_PACK "ValidationTable[.]APackRecordingWithTheGaussianRecipe")
add_dependencies(integration_validation_table_test clothmpc clothmpc_model_linear_com clothmpc_solver_ipopt
  clothmpc_observer_none clothmpc_robot_ideal clothmpc_sensor_ideal)
target_compile_definitions(integration_validation_table_test PRIVATE CLOTHMPC_BIN="$<TARGET_FILE:clothmpc>")

# solver/sqp on the MPC problems of the closed loop of configs/sim_lin.json, which the host runs
# once per test process (the recorded requests), against Ipopt and a dense reference; also its
# QP, stops, settings and C ABI. It links the plug-in's core library and uses the solver through
# the handle the plug-in exports (sqp_entry.h), since it shares Eigen objects with the host.
# The ABI tests load the built plug-ins by their paths (Ipopt is a reference); the closed loop
# loads its plug-ins from <bin>/../lib/clothmpc/plugins.
clothmpc_add_test(solver_sqp_test SOURCES sqp_solver_test.cc
  LINK clothmpc_solver_sqp_core clothmpc::mpc clothmpc::runner ${CMAKE_DL_LIBS} LABELS integration)
target_compile_definitions(solver_sqp_test PRIVATE
  CLOTHMPC_SOLVER_SQP_PATH="$<TARGET_FILE:clothmpc_solver_sqp>"
  CLOTHMPC_SOLVER_IPOPT_PATH="$<TARGET_FILE:clothmpc_solver_ipopt>")
add_dependencies(solver_sqp_test clothmpc_solver_sqp clothmpc_solver_ipopt
  clothmpc_model_linear_com clothmpc_observer_none clothmpc_robot_ideal clothmpc_sensor_ideal)
if(CLOTHMPC_SQP_NATIVE_PLUGIN)
  # The build of solver/sqp with its kernels for this processor, against the configured one.
  target_compile_definitions(solver_sqp_test PRIVATE
    CLOTHMPC_SOLVER_SQP_NATIVE_PATH="${CLOTHMPC_SQP_NATIVE_PLUGIN}")
  add_dependencies(solver_sqp_test clothmpc_solver_sqp_native)
endif()
