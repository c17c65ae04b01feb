# effect/sag_offset: an extra vertical acceleration of every node (a gravity offset).
clothmpc_add_plugin(effect sag_offset SOURCES src/sag_offset_effect.cc LINK clothmpc::plugin_kit)

if(CLOTHMPC_BUILD_TESTS)
  clothmpc_add_test(effect_sag_offset_test SOURCES tests/sag_offset_test.cc
    LINK clothmpc::plugin_kit clothmpc::effect_test_harness LABELS effects)
  target_compile_definitions(effect_sag_offset_test PRIVATE
    CLOTHMPC_EFFECT_PLUGIN="$<TARGET_FILE:clothmpc_effect_sag_offset>")
  add_dependencies(effect_sag_offset_test clothmpc_effect_sag_offset)
endif()
