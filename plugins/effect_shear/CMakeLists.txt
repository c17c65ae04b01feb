# effect/shear: shear springs on the diagonals of every quad.
clothmpc_add_effect_plugin(shear SOURCES src/shear_effect.cc TESTS tests/shear_test.cc)
