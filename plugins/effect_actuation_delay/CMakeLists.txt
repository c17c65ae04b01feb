# effect/actuation_delay: the grasped corners follow the command late (whole and fractional steps).
clothmpc_add_effect_plugin(actuation_delay SOURCES src/actuation_delay_effect.cc
  TESTS tests/actuation_delay_test.cc)
