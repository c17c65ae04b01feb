# effect/drag: aerodynamic drag along the cloth normal, linear and quadratic in the normal
# velocity. Its include/ folder holds the header-only helpers every effect/* plug-in shares
# (parameters and entry checks, mesh geometry and the normal-pressure law, timed histories, the
# test harness), as observer_bsom does for the filters.
add_library(clothmpc_effect_common INTERFACE)
add_library(clothmpc::effect_common ALIAS clothmpc_effect_common)
target_include_directories(clothmpc_effect_common INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(clothmpc_effect_common INTERFACE clothmpc::sdk Eigen3::Eigen)

clothmpc_add_plugin(effect drag SOURCES src/drag_effect.cc LINK clothmpc::effect_common)
clothmpc_set_warnings(clothmpc_effect_drag)

if(CLOTHMPC_BUILD_TESTS)
  clothmpc_add_test(effect_drag_test SOURCES tests/drag_test.cc
    LINK clothmpc::effect_common clothmpc::loader clothmpc::mesh clothmpc::common LABELS effects)
  target_compile_definitions(effect_drag_test PRIVATE
    CLOTHMPC_EFFECT_PLUGIN="$<TARGET_FILE:clothmpc_effect_drag>")
  add_dependencies(effect_drag_test clothmpc_effect_drag)
endif()
