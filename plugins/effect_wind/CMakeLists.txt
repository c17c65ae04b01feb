# effect/wind: a constant wind, the normal-pressure law of effect/drag with the velocity
# relative to the air.
clothmpc_add_plugin(effect wind SOURCES src/wind_effect.cc LINK clothmpc::plugin_kit)

if(CLOTHMPC_BUILD_TESTS)
  clothmpc_add_test(effect_wind_test SOURCES tests/wind_test.cc
    LINK clothmpc::plugin_kit clothmpc::effect_test_harness LABELS effects)
  target_compile_definitions(effect_wind_test PRIVATE
    CLOTHMPC_EFFECT_PLUGIN="$<TARGET_FILE:clothmpc_effect_wind>")
  add_dependencies(effect_wind_test clothmpc_effect_wind)
endif()
