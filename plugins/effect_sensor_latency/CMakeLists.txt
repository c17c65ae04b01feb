# effect/sensor_latency: the model reports the state of latency_s ago.
clothmpc_add_plugin(effect sensor_latency SOURCES src/sensor_latency_effect.cc LINK clothmpc::plugin_kit)

if(CLOTHMPC_BUILD_TESTS)
  clothmpc_add_test(effect_sensor_latency_test SOURCES tests/sensor_latency_test.cc
    LINK clothmpc::plugin_kit clothmpc::effect_test_harness LABELS effects)
  target_compile_definitions(effect_sensor_latency_test PRIVATE
    CLOTHMPC_EFFECT_PLUGIN="$<TARGET_FILE:clothmpc_effect_sensor_latency>")
  add_dependencies(effect_sensor_latency_test clothmpc_effect_sensor_latency)
endif()
