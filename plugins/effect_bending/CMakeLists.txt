# effect/bending: discrete bending springs on the second differences along rows and columns.
clothmpc_add_plugin(effect bending SOURCES src/bending_effect.cc LINK clothmpc::plugin_kit)

if(CLOTHMPC_BUILD_TESTS)
  clothmpc_add_test(effect_bending_test SOURCES tests/bending_test.cc
    LINK clothmpc::plugin_kit clothmpc::effect_test_harness LABELS effects)
  target_compile_definitions(effect_bending_test PRIVATE
    CLOTHMPC_EFFECT_PLUGIN="$<TARGET_FILE:clothmpc_effect_bending>")
  add_dependencies(effect_bending_test clothmpc_effect_bending)
endif()
