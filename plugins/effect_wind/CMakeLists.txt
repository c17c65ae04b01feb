# effect/wind: a constant wind, the normal-pressure law of effect/drag with the velocity
# relative to the air.
clothmpc_add_effect_plugin(wind SOURCES src/wind_effect.cc TESTS tests/wind_test.cc)
