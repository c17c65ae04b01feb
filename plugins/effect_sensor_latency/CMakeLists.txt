# effect/sensor_latency: the model reports the state of latency_s ago.
clothmpc_add_plugin(effect sensor_latency SOURCES src/sensor_latency_effect.cc LINK clothmpc::effect_common)
clothmpc_set_warnings(clothmpc_effect_sensor_latency)

if(CLOTHMPC_BUILD_TESTS)
  clothmpc_add_test(effect_sensor_latency_test SOURCES tests/sensor_latency_test.cc
    LINK clothmpc::effect_common clothmpc::loader clothmpc::mesh clothmpc::common LABELS effects)
  target_compile_definitions(effect_sensor_latency_test PRIVATE
    CLOTHMPC_EFFECT_PLUGIN="$<TARGET_FILE:clothmpc_effect_sensor_latency>")
  add_dependencies(effect_sensor_latency_test clothmpc_effect_sensor_latency)
endif()
