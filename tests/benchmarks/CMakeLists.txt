# bench_mpc: one MPC solve (Prepare + solve + Accept) per solver plug-in x n x Hp x rigid link x
# warm/cold, on the requests recorded from the default closed loop (see mpc_benchmark.cc).
if(CLOTHMPC_BUILD_BENCHMARKS)
  add_executable(bench_mpc mpc_benchmark.cc)
  target_link_libraries(bench_mpc PRIVATE clothmpc::runner benchmark::benchmark)
  target_compile_definitions(bench_mpc PRIVATE CLOTHMPC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  clothmpc_set_warnings(bench_mpc)
  # The plug-ins the recorded closed loop and the replays load from <bin>/../lib/clothmpc/plugins.
  add_dependencies(bench_mpc clothmpc_solver_sqp clothmpc_solver_ipopt clothmpc_solver_nlopt
    clothmpc_model_linear_com clothmpc_observer_none clothmpc_robot_ideal clothmpc_sensor_ideal)
  if(CLOTHMPC_SQP_NATIVE_PLUGIN)
    # The rows solver:sqp-native: solver/sqp with its kernels built for this processor.
    target_compile_definitions(bench_mpc PRIVATE
      CLOTHMPC_SOLVER_SQP_NATIVE_PATH="${CLOTHMPC_SQP_NATIVE_PLUGIN}")
    add_dependencies(bench_mpc clothmpc_solver_sqp_native)
  endif()
endif()

# bench_effects: one model step plain and wrapped with effects (the wrapper's cost).
if(CLOTHMPC_BUILD_BENCHMARKS)
  add_executable(bench_effects effect_wrapper_benchmark.cc)
  target_link_libraries(bench_effects PRIVATE clothmpc::runner benchmark::benchmark)
  clothmpc_set_warnings(bench_effects)
  add_dependencies(bench_effects clothmpc_model_linear_com clothmpc_model_fem_som clothmpc_effect_drag
    clothmpc_effect_wind clothmpc_effect_actuation_delay clothmpc_effect_sensor_latency clothmpc_effect_hem_mass
    clothmpc_effect_bending clothmpc_effect_shear clothmpc_effect_sag_offset clothmpc_effect_gripper_compliance)
endif()

# bench_diagnose: clothmpc diagnose on longer recordings, the FEM at n 10 and more seeds than
# the CI suite affords (see diagnose_benchmark.cc); runs the CLI as a user would.
if(CLOTHMPC_BUILD_BENCHMARKS AND CLOTHMPC_BUILD_TESTS)
  add_executable(bench_diagnose diagnose_benchmark.cc)
  target_link_libraries(bench_diagnose PRIVATE clothmpc_test_cli_runner benchmark::benchmark)
  target_include_directories(bench_diagnose PRIVATE ${PROJECT_SOURCE_DIR}/tests/integration)
  target_compile_definitions(bench_diagnose PRIVATE CLOTHMPC_TEST_PLUGIN_DIR="${PROJECT_BINARY_DIR}/tests/fixtures/test_plugins")
  clothmpc_set_warnings(bench_diagnose)
  add_dependencies(bench_diagnose clothmpc clothmpc_model_fem_som clothmpc_model_bullet_som clothmpc_model_linear_com clothmpc_sensor_rgbd_sim
    clothmpc_solver_sqp clothmpc_observer_none clothmpc_robot_ideal clothmpc_effect_drag clothmpc_effect_wind
    clothmpc_effect_actuation_delay clothmpc_effect_sensor_latency clothmpc_effect_hem_mass clothmpc_effect_bending
    clothmpc_effect_shear clothmpc_effect_sag_offset clothmpc_effect_gripper_compliance clothmpc_model_xpbd_cloth)
endif()
