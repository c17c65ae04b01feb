# effect/sag_offset: an extra vertical acceleration of every node (a gravity offset).
clothmpc_add_effect_plugin(sag_offset SOURCES src/sag_offset_effect.cc
  TESTS tests/sag_offset_test.cc)
