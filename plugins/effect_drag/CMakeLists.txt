# effect/drag: aerodynamic drag along the cloth normal, linear and quadratic in the normal
# velocity. The helpers every effect/* plug-in shares live in core/plugin_kit.
clothmpc_add_plugin(effect drag SOURCES src/drag_effect.cc LINK clothmpc::plugin_kit)

if(CLOTHMPC_BUILD_TESTS)
  clothmpc_add_test(effect_drag_test SOURCES tests/drag_test.cc
    LINK clothmpc::plugin_kit clothmpc::effect_test_harness LABELS effects)
  target_compile_definitions(effect_drag_test PRIVATE
    CLOTHMPC_EFFECT_PLUGIN="$<TARGET_FILE:clothmpc_effect_drag>")
  add_dependencies(effect_drag_test clothmpc_effect_drag)
endif()
