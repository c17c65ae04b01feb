# effect/gripper_compliance: the upper corners sag under the cloth's weight and inertia.
clothmpc_add_effect_plugin(gripper_compliance SOURCES src/gripper_compliance_effect.cc
  TESTS tests/gripper_compliance_test.cc)
