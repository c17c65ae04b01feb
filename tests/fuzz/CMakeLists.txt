# The fuzz targets' inputs replayed in the ordinary (gcc) build: every crash input the fuzzer
# found and that was kept (regressions/<target>/), and the seed corpus. The targets themselves
# are built with clang by tools/fuzz (tools/fuzz/run), outside this tree.
set(fuzz_libs_config clothmpc::config clothmpc::runner clothmpc::common)
set(fuzz_libs_csv clothmpc::common)
set(fuzz_libs_trajectory clothmpc::reference clothmpc::common)
set(fuzz_libs_recording clothmpc::recording clothmpc::common)
set(fuzz_seeds_config ${PROJECT_SOURCE_DIR}/configs)
set(fuzz_seeds_csv ${CMAKE_CURRENT_SOURCE_DIR}/seeds/csv)
set(fuzz_seeds_trajectory ${PROJECT_SOURCE_DIR}/configs/trajectories)
set(fuzz_seeds_recording ${CMAKE_CURRENT_SOURCE_DIR}/seeds/recording)
foreach(target config csv trajectory recording)
  add_executable(fuzz_replay_${target} replay_main.cc ${target}_fuzz.cc)
  target_link_libraries(fuzz_replay_${target} PRIVATE ${fuzz_libs_${target}})
  set_target_properties(fuzz_replay_${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/tests")
  clothmpc_set_warnings(fuzz_replay_${target})
  add_test(NAME fuzz_replay_${target}
    COMMAND fuzz_replay_${target} ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${target} ${fuzz_seeds_${target}})
  set_tests_properties(fuzz_replay_${target} PROPERTIES LABELS "fuzz;reliability" TIMEOUT 120)
endforeach()
