# plugin_kit: what several plug-ins share, on top of the SDK only (header-only, compiled into
# each plug-in): the effects' base class with their parameters and export, the delay effects'
# base, cloth geometry and timed histories (clothmpc/effects/), the filters' moving-average
# engine with their options and export, the measurement checks and the nested host model of the
# B-SOM (clothmpc/observers/), the solvers' option table and export (clothmpc/solvers/), a base
# for grid models (clothmpc/kit/). Installed with the SDK, so that
# out-of-tree plug-ins can use it too.
add_library(clothmpc_plugin_kit INTERFACE)
add_library(clothmpc::plugin_kit ALIAS clothmpc_plugin_kit)
target_include_directories(clothmpc_plugin_kit INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(clothmpc_plugin_kit INTERFACE clothmpc::sdk Eigen3::Eigen)
set_target_properties(clothmpc_plugin_kit PROPERTIES EXPORT_NAME plugin_kit)
install(TARGETS clothmpc_plugin_kit EXPORT clothmpcTargets)
install(DIRECTORY include/ DESTINATION include)
