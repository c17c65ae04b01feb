# effect/sensor_latency: the model reports the state of latency_s ago.
clothmpc_add_effect_plugin(sensor_latency SOURCES src/sensor_latency_effect.cc
  TESTS tests/sensor_latency_test.cc)
