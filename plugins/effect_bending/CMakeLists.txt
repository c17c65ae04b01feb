# effect/bending: discrete bending springs on the second differences along rows and columns.
clothmpc_add_effect_plugin(bending SOURCES src/bending_effect.cc TESTS tests/bending_test.cc)
