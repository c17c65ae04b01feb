# runner: the experiment (schema, validation, components) and the closed loop with the
# real-time scheduler, KPIs and run output.
clothmpc_add_package(runner SOURCES src/experiment_schema.cc src/experiment_spec.cc src/experiment.cc src/run_record.cc
  src/closed_loop.cc src/closed_loop_replay.cc src/output.cc src/mesh_log.cc src/replay.cc src/horizon.cc src/effect_model.cc
  src/effect_linear.cc src/command_guard.cc src/sequence_player.cc src/kpi_accumulator.cc src/plant.cc src/feedback.cc src/scheduler.cc
  PUBLIC clothmpc::loader clothmpc::config clothmpc::mpc clothmpc::reference clothmpc::mesh
  clothmpc::recording
  PRIVATE clothmpc::common clothmpc::vision Threads::Threads)
# Runs of this executable as child processes (a sweep's runs, learning rollouts, sim-vs-real).
target_sources(clothmpc_runner PRIVATE src/child_process.cc)
if(CLOTHMPC_BUILD_TESTS)
  # The loop's units without a subprocess: the guard, the hold and fallback counting, the
  # time alignment, and the plant shared with clothmpc_wam_sim_node.
  clothmpc_add_test(runner_loop_units_test SOURCES tests/loop_units_test.cc
    LINK clothmpc::runner clothmpc::mesh clothmpc::common LABELS runner)
  clothmpc_add_test(runner_mesh_log_test SOURCES tests/mesh_log_test.cc
    LINK clothmpc::runner clothmpc::mesh clothmpc::common LABELS runner)
  # The typed experiment: the parse, and every default and range written once (in the schema).
  clothmpc_add_test(runner_experiment_spec_test SOURCES tests/experiment_spec_test.cc
    LINK clothmpc::runner clothmpc::common LABELS runner)
  # A finished run folder read as a run reads its config (run_record.h).
  clothmpc_add_test(runner_run_record_test SOURCES tests/run_record_test.cc
    LINK clothmpc::runner clothmpc::common LABELS runner)
  clothmpc_add_test(runner_plant_test SOURCES tests/plant_test.cc
    LINK clothmpc::runner clothmpc::mesh clothmpc::common LABELS runner)
endif()
