# Workspace helpers: every package and test is declared through these, so flags live in one
# place (style.md, "CMake").
include_guard(GLOBAL)
include(GoogleTest)

# clothmpc_set_warnings(<target>) is defined in clothmpc_plugin.cmake, which third-party
# plug-ins get with find_package(clothmpc): the same flags for both.
include(${CMAKE_CURRENT_LIST_DIR}/clothmpc_plugin.cmake)

# clothmpc_add_package(<pkg> SOURCES ... [PUBLIC ...] [PRIVATE ...])
# A static, position-independent library clothmpc_<pkg> (alias clothmpc::<pkg>) whose public
# headers live in <pkg>/include/clothmpc/<pkg>/.
function(clothmpc_add_package pkg)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC;PRIVATE" ${ARGN})
  add_library(clothmpc_${pkg} STATIC ${ARG_SOURCES})
  add_library(clothmpc::${pkg} ALIAS clothmpc_${pkg})
  target_include_directories(clothmpc_${pkg} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:include>)
  target_link_libraries(clothmpc_${pkg} PUBLIC ${ARG_PUBLIC} PRIVATE ${ARG_PRIVATE})
  set_target_properties(clothmpc_${pkg} PROPERTIES POSITION_INDEPENDENT_CODE ON
    CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
  target_compile_features(clothmpc_${pkg} PUBLIC cxx_std_17)
  clothmpc_set_warnings(clothmpc_${pkg})
endfunction()

# clothmpc_add_test(<name> SOURCES ... [LINK ...] [LABELS ...] [DATA_PACK regex...])
# One GoogleTest executable; its tests are discovered when ctest runs (not at build time).
# DATA_PACK: the tests (full gtest names, CMake regexes) that read the authors' data pack get
# the label data_pack, which tools/test leaves out on a machine without the pack (docs/getting-started.md
# "Data pack"); LABELS data_pack marks every test of the executable.
function(clothmpc_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LINK;LABELS;DATA_PACK" ${ARGN})
  # A plug-in's own tests do not link the host's runner either (dependencies run one way,
  # docs/architecture.md): what they need of the host is the loader; a test of the closed loop
  # belongs in tests/integration.
  if(CMAKE_CURRENT_SOURCE_DIR MATCHES "^${PROJECT_SOURCE_DIR}/plugins/" AND
     ("clothmpc::runner" IN_LIST ARG_LINK OR "clothmpc_runner" IN_LIST ARG_LINK))
    message(FATAL_ERROR "${name}: a plug-in's test links the host's runner; link "
      "clothmpc::loader (nested components: loader::HostServices) or move the test to "
      "tests/integration")
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LINK} GTest::gtest_main GTest::gmock)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/tests")
  clothmpc_set_warnings(${name})
  target_compile_definitions(${name} PRIVATE
    CLOTHMPC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    CLOTHMPC_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST
    PROPERTIES ENVIRONMENT "CLOTHMPC_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  # Labels are set after discovery from the list of discovered tests: a list handed through
  # gtest_discover_tests' PROPERTIES is flattened, and every label after the first would be
  # read as a property name.
  if(ARG_LABELS OR ARG_DATA_PACK)
    set(script "${CMAKE_CURRENT_BINARY_DIR}/${name}_labels.cmake")
    file(WRITE "${script}"
      "foreach(t IN LISTS ${name}_TESTS)\n"
      "  set(labels \"${ARG_LABELS}\")\n")
    foreach(pattern IN LISTS ARG_DATA_PACK)
      file(APPEND "${script}"
        "  if(t MATCHES \"${pattern}\")\n"
        "    list(APPEND labels data_pack)\n"
        "  endif()\n")
    endforeach()
    file(APPEND "${script}"
      "  list(REMOVE_DUPLICATES labels)\n"
      "  if(labels)\n"
      "    set_tests_properties(\"\${t}\" PROPERTIES LABELS \"\${labels}\")\n"
      "  endif()\n"
      "endforeach()\n")
    set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${script}")
  endif()
endfunction()

# clothmpc_add_plugin_test(<name> PLUGIN <target> PATH_MACRO <macro> SOURCES ... [LINK ...]
#                          [LABELS ...] [DATA_PACK regex...])
# A plug-in's test that loads the built plug-in by its path, as the host does (its C-vtable
# tests dlopen it): clothmpc_add_test with the library's path as the macro <macro> and the
# plug-in built before the test.
function(clothmpc_add_plugin_test name)
  cmake_parse_arguments(ARG "" "PLUGIN;PATH_MACRO" "SOURCES;LINK;LABELS;DATA_PACK" ${ARGN})
  clothmpc_add_test(${name} SOURCES ${ARG_SOURCES} LINK ${ARG_LINK} ${CMAKE_DL_LIBS}
    LABELS ${ARG_LABELS} DATA_PACK ${ARG_DATA_PACK})
  target_compile_definitions(${name} PRIVATE ${ARG_PATH_MACRO}="$<TARGET_FILE:${ARG_PLUGIN}>")
  add_dependencies(${name} ${ARG_PLUGIN})
endfunction()

# clothmpc_add_plugin_benchmark(<name> SOURCES ... LINK ...)
# A plug-in's Google Benchmark executable, on the plug-in's core library (in LINK).
function(clothmpc_add_plugin_benchmark name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LINK" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LINK} benchmark::benchmark)
  clothmpc_set_warnings(${name})
endfunction()

# clothmpc_add_effect_plugin(<name> SOURCES ... TESTS ...)
# A shipped effect plug-in effect/<name> on the plug-in kit (core/plugin_kit) and its unit test
# effect_<name>_test (label effects), which loads the built plug-in through the host's loader
# (the effect harness of tests/support) so that every call crosses the C ABI as in a run.
function(clothmpc_add_effect_plugin name)
  cmake_parse_arguments(ARG "" "" "SOURCES;TESTS" ${ARGN})
  clothmpc_add_plugin(effect ${name} SOURCES ${ARG_SOURCES} LINK clothmpc::plugin_kit)
  if(CLOTHMPC_BUILD_TESTS)
    clothmpc_add_plugin_test(effect_${name}_test
      PLUGIN clothmpc_effect_${name} PATH_MACRO CLOTHMPC_EFFECT_PLUGIN SOURCES ${ARG_TESTS}
      LINK clothmpc::plugin_kit clothmpc::effect_test_harness clothmpc::test_support
      LABELS effects)
  endif()
endfunction()
