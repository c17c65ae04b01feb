# app: the `clothmpc` command-line host (build/bin/clothmpc).
add_executable(clothmpc src/main.cc)
target_link_libraries(clothmpc PRIVATE clothmpc::runner clothmpc::config clothmpc::loader clothmpc::common)
clothmpc_set_warnings(clothmpc)
# clothmpc report: the error decomposition of the paper's Sec. V-F (plot: tools/plot/run_report.py).
target_sources(clothmpc PRIVATE src/report_command.cc)
# clothmpc learn: model identification with REPS or NLopt learners (core/learn).
target_sources(clothmpc PRIVATE src/learn_command.cc src/learn_util.cc src/learn_controller.cc src/child_process.cc)
target_link_libraries(clothmpc PRIVATE clothmpc::learn)
# clothmpc sweep: matrices of runs as separate processes (a local pool or a Slurm job array),
# resumable, results.csv.
target_sources(clothmpc PRIVATE src/sweep_command.cc src/sweep/matrix.cc src/sweep/plan.cc src/sweep/results.cc
  src/sweep/local_pool.cc src/sweep/slurm_backend.cc src/sweep/options.cc src/sweep/io.cc)
# clothmpc plot: the ablation figures of a sweep folder (tools/plot/sweep_plot.py).
target_sources(clothmpc PRIVATE src/plot_command.cc)
# clothmpc replay-closed-loop: the controller and B-SOM on the authors' real closed-loop runs.
target_sources(clothmpc PRIVATE src/replay_closed_loop_command.cc src/closed_loop_index.cc)
# clothmpc sim-vs-real: the simulated scheme run as each real closed-loop run, both errors the same way.
target_sources(clothmpc PRIVATE src/sim_vs_real_command.cc)
# ROS 1 bags: clothmpc import --rosbag, and /output/rosbag (core/rosbag_io).
target_sources(clothmpc PRIVATE src/rosbag_command.cc)
target_link_libraries(clothmpc PRIVATE clothmpc::rosbag_io clothmpc::ros_msgs)
# clothmpc synth / diagnose: the discrepancy workflow (host/diagnose).
target_sources(clothmpc PRIVATE src/diagnose_command.cc)
target_link_libraries(clothmpc PRIVATE clothmpc::diagnose)
# Plug-ins use only their own copies of what they link; the host must not re-export symbols.
install(TARGETS clothmpc RUNTIME DESTINATION bin)
