# effect/gripper_compliance: the upper corners sag under the cloth's weight and inertia.
clothmpc_add_plugin(effect gripper_compliance SOURCES src/gripper_compliance_effect.cc LINK clothmpc::plugin_kit)

if(CLOTHMPC_BUILD_TESTS)
  clothmpc_add_test(effect_gripper_compliance_test SOURCES tests/gripper_compliance_test.cc
    LINK clothmpc::plugin_kit clothmpc::effect_test_harness LABELS effects)
  target_compile_definitions(effect_gripper_compliance_test PRIVATE
    CLOTHMPC_EFFECT_PLUGIN="$<TARGET_FILE:clothmpc_effect_gripper_compliance>")
  add_dependencies(effect_gripper_compliance_test clothmpc_effect_gripper_compliance)
endif()
