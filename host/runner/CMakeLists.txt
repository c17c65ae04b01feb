# runner: the experiment (schema, validation, components) and the closed loop with the
# real-time scheduler, KPIs and run output.
clothmpc_add_package(runner SOURCES src/experiment_schema.cc src/experiment.cc
  src/closed_loop.cc src/closed_loop_replay.cc src/output.cc src/replay.cc src/horizon.cc src/effect_model.cc
  src/effect_linear.cc
  PUBLIC clothmpc::loader clothmpc::config clothmpc::mpc clothmpc::reference clothmpc::mesh
  clothmpc::recording
  PRIVATE clothmpc::common clothmpc::vision Threads::Threads)
