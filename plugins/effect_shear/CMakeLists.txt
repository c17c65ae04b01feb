# effect/shear: shear springs on the diagonals of every quad.
clothmpc_add_plugin(effect shear SOURCES src/shear_effect.cc LINK clothmpc::plugin_kit)

if(CLOTHMPC_BUILD_TESTS)
  clothmpc_add_test(effect_shear_test SOURCES tests/shear_test.cc
    LINK clothmpc::plugin_kit clothmpc::effect_test_harness LABELS effects)
  target_compile_definitions(effect_shear_test PRIVATE
    CLOTHMPC_EFFECT_PLUGIN="$<TARGET_FILE:clothmpc_effect_shear>")
  add_dependencies(effect_shear_test clothmpc_effect_shear)
endif()
