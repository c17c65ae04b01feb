# effect/drag: aerodynamic drag along the cloth normal, linear and quadratic in the normal
# velocity. The helpers every effect/* plug-in shares live in core/plugin_kit.
clothmpc_add_effect_plugin(drag SOURCES src/drag_effect.cc TESTS tests/drag_test.cc)
