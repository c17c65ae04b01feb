# sweep: matrices of runs (`clothmpc sweep`, docs/sweeps.md): the matrix file and its points,
# the plan of run folders named by a hash of what determines each result, the local process
# pool and the Slurm job array, and results.csv rebuilt from the run folders.
clothmpc_add_package(sweep SOURCES src/matrix.cc src/plan.cc src/results.cc src/local_pool.cc
  src/slurm_backend.cc src/io.cc
  PUBLIC nlohmann_json::nlohmann_json
  PRIVATE clothmpc::runner clothmpc::config clothmpc::loader clothmpc::reference clothmpc::common)
if(CLOTHMPC_BUILD_TESTS)
  clothmpc_add_test(sweep_matrix_test SOURCES tests/matrix_test.cc
    LINK clothmpc::sweep clothmpc::common LABELS sweep)
endif()
