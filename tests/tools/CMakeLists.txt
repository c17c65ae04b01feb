# The Python tools in tools/ that report measurements, tested on recordings the test makes.
find_program(CLOTHMPC_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
add_test(NAME tools_horizon_ceiling_test
  COMMAND ${CLOTHMPC_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/horizon_ceiling_test.py
    --tool ${PROJECT_SOURCE_DIR}/tools/horizon_ceiling --work ${CMAKE_CURRENT_BINARY_DIR}/horizon_ceiling_test)
set_tests_properties(tools_horizon_ceiling_test PROPERTIES LABELS "horizon;tools" TIMEOUT 300)
add_test(NAME tools_frames_at_grasp_width_test
  COMMAND ${CLOTHMPC_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/frames_at_grasp_width_test.py
    --tool ${PROJECT_SOURCE_DIR}/tools/frames_at_grasp_width --work ${CMAKE_CURRENT_BINARY_DIR}/frames_at_grasp_width_test)
set_tests_properties(tools_frames_at_grasp_width_test PROPERTIES LABELS "horizon;tools" TIMEOUT 120)
add_test(NAME tools_skill_plot_test
  COMMAND ${CLOTHMPC_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/skill_plot_test.py
    --tool ${PROJECT_SOURCE_DIR}/tools/plot/skill_plot.py --work ${CMAKE_CURRENT_BINARY_DIR}/skill_plot_test)
set_tests_properties(tools_skill_plot_test PROPERTIES LABELS "horizon;tools;plot" TIMEOUT 120)
add_test(NAME tools_cross_summary_test
  COMMAND ${CLOTHMPC_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/cross_summary_test.py
    --tool ${PROJECT_SOURCE_DIR}/tools/diagnose/cross_summary.py --work ${CMAKE_CURRENT_BINARY_DIR}/cross_summary_test)
set_tests_properties(tools_cross_summary_test PROPERTIES LABELS "diagnose;tools" TIMEOUT 60)
