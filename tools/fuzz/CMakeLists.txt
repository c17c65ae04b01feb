# The libFuzzer targets (tests/fuzz/*_fuzz.cc), built with clang in a tree of their own:
#   cmake -S tools/fuzz -B build/fuzz -DCMAKE_CXX_COMPILER=clang++ && cmake --build build/fuzz
# (tools/fuzz/run does both and runs each target for a bounded time). Only the loaders are
# compiled, straight from their sources, with -fsanitize=fuzzer,address,undefined: the config
# parser and validator (core/config, the host's experiment schema), the numeric CSV reader
# (core/common), the trajectory loader (core/reference) and the recording loaders
# (core/recording, with core/mesh).
cmake_minimum_required(VERSION 3.25)
project(clothmpc_fuzz LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "the fuzz targets need clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
endif()
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)

get_filename_component(root "${CMAKE_CURRENT_SOURCE_DIR}/../.." ABSOLUTE)
set(sanitizers -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)

# The loaders as one library, instrumented for coverage (fuzzer-no-link) and the sanitizers.
add_library(clothmpc_fuzz_loaders STATIC
  ${root}/core/common/src/csv.cc ${root}/core/common/src/error.cc ${root}/core/common/src/paths.cc ${root}/core/common/src/atomic_file.cc
  ${root}/core/common/src/input_file.cc
  ${root}/core/config/src/config.cc ${root}/core/config/src/schema.cc
  ${root}/core/mesh/src/mesh.cc ${root}/core/mesh/src/frames.cc
  ${root}/core/reference/src/trajectory.cc
  ${root}/core/recording/src/recording.cc ${root}/core/recording/src/pack_import.cc
  ${root}/host/runner/src/experiment_schema.cc)
target_include_directories(clothmpc_fuzz_loaders PUBLIC
  ${root}/core/common/include ${root}/core/config/include ${root}/core/mesh/include
  ${root}/core/reference/include ${root}/core/recording/include ${root}/core/sdk/include
  ${root}/core/mpc/include ${root}/host/loader/include ${root}/host/runner/include)
target_link_libraries(clothmpc_fuzz_loaders PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json)
target_compile_options(clothmpc_fuzz_loaders PUBLIC ${sanitizers} -fsanitize=fuzzer-no-link)
target_link_options(clothmpc_fuzz_loaders PUBLIC ${sanitizers})
target_compile_definitions(clothmpc_fuzz_loaders PRIVATE CLOTHMPC_COMPILED_SOURCE_DIR="${root}")

foreach(target config csv trajectory recording)
  add_executable(fuzz_${target} ${root}/tests/fuzz/${target}_fuzz.cc)
  target_link_libraries(fuzz_${target} PRIVATE clothmpc_fuzz_loaders)
  target_compile_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
endforeach()
