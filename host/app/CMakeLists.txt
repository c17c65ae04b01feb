# app: the `clothmpc` command-line host (build/bin/clothmpc). Every command lives in the library
# clothmpc_app_commands (its registry, commands.cc, is what the tests beside it check); the
# executable is main.cc, which only dispatches.
configure_file(version.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/clothmpc_version.h @ONLY)
add_library(clothmpc_app_commands STATIC src/command_line.cc src/commands.cc src/python_script.cc
  src/run_command.cc src/import_command.cc src/replay_command.cc)
target_include_directories(clothmpc_app_commands PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src
  ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(clothmpc_app_commands PUBLIC clothmpc::runner clothmpc::config clothmpc::loader clothmpc::common
  clothmpc::recording)
clothmpc_set_warnings(clothmpc_app_commands)
# clothmpc report: the error decomposition of the paper's Sec. V-F (plot: tools/plot/run_report.py).
target_sources(clothmpc_app_commands PRIVATE src/report_command.cc)
target_link_libraries(clothmpc_app_commands PUBLIC clothmpc::report)
# clothmpc learn: model identification and controller learning (host/learning).
target_sources(clothmpc_app_commands PRIVATE src/learn_command.cc src/learn_util.cc src/learn_controller.cc)
target_link_libraries(clothmpc_app_commands PUBLIC clothmpc::learning)
# clothmpc sweep: matrices of runs as separate processes (host/sweep: a local pool or a Slurm job array),
# resumable, results.csv.
target_sources(clothmpc_app_commands PRIVATE src/sweep_command.cc)
target_link_libraries(clothmpc_app_commands PUBLIC clothmpc::sweep)
# clothmpc plot: the ablation figures of a sweep folder (tools/plot/sweep_plot.py).
target_sources(clothmpc_app_commands PRIVATE src/plot_command.cc)
# clothmpc replay-closed-loop: the controller and B-SOM on the authors' real closed-loop runs.
target_sources(clothmpc_app_commands PRIVATE src/replay_closed_loop_command.cc src/closed_loop_run.cc)
# clothmpc sim-vs-real: the simulated scheme run as each real closed-loop run, both errors the same way.
target_sources(clothmpc_app_commands PRIVATE src/sim_vs_real_command.cc src/camera_check_command.cc)
target_link_libraries(clothmpc_app_commands PUBLIC clothmpc::sim_vs_real)
# ROS 1 bags: clothmpc import --rosbag, and /output/rosbag (core/rosbag_io).
target_sources(clothmpc_app_commands PRIVATE src/rosbag_command.cc)
target_link_libraries(clothmpc_app_commands PUBLIC clothmpc::rosbag_io clothmpc::ros_msgs)
# clothmpc synth / diagnose: the discrepancy workflow (host/diagnose).
target_sources(clothmpc_app_commands PRIVATE src/diagnose_command.cc)
target_link_libraries(clothmpc_app_commands PUBLIC clothmpc::diagnose)

# clothmpc view: the 3D replay page and the RViz replay (host/view).
target_sources(clothmpc_app_commands PRIVATE src/view_command.cc)
target_link_libraries(clothmpc_app_commands PUBLIC clothmpc::view)

add_executable(clothmpc src/main.cc)
target_link_libraries(clothmpc PRIVATE clothmpc_app_commands)
clothmpc_set_warnings(clothmpc)
# Plug-ins use only their own copies of what they link; the host must not re-export symbols.
install(TARGETS clothmpc RUNTIME DESTINATION bin)

if(CLOTHMPC_BUILD_TESTS)
  clothmpc_add_test(app_command_line_test SOURCES tests/command_line_test.cc
    LINK clothmpc_app_commands LABELS app)
  target_compile_definitions(app_command_line_test PRIVATE CLOTHMPC_PROJECT_VERSION="${PROJECT_VERSION}")
endif()
