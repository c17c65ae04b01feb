# effect/actuation_delay: the grasped corners follow the command late (whole and fractional steps).
clothmpc_add_plugin(effect actuation_delay SOURCES src/actuation_delay_effect.cc LINK clothmpc::plugin_kit)

if(CLOTHMPC_BUILD_TESTS)
  clothmpc_add_test(effect_actuation_delay_test SOURCES tests/actuation_delay_test.cc
    LINK clothmpc::plugin_kit clothmpc::effect_test_harness LABELS effects)
  target_compile_definitions(effect_actuation_delay_test PRIVATE
    CLOTHMPC_EFFECT_PLUGIN="$<TARGET_FILE:clothmpc_effect_actuation_delay>")
  add_dependencies(effect_actuation_delay_test clothmpc_effect_actuation_delay)
endif()
