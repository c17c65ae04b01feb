# effect/hem_mass: extra mass on the bottom row, with its weight and inertia (the mass hook).
clothmpc_add_plugin(effect hem_mass SOURCES src/hem_mass_effect.cc LINK clothmpc::plugin_kit)

if(CLOTHMPC_BUILD_TESTS)
  clothmpc_add_test(effect_hem_mass_test SOURCES tests/hem_mass_test.cc
    LINK clothmpc::plugin_kit clothmpc::effect_test_harness LABELS effects)
  target_compile_definitions(effect_hem_mass_test PRIVATE
    CLOTHMPC_EFFECT_PLUGIN="$<TARGET_FILE:clothmpc_effect_hem_mass>")
  add_dependencies(effect_hem_mass_test clothmpc_effect_hem_mass)
endif()
