# effect/hem_mass: extra mass on the bottom row, with its weight and inertia (the mass hook).
clothmpc_add_effect_plugin(hem_mass SOURCES src/hem_mass_effect.cc TESTS tests/hem_mass_test.cc)
