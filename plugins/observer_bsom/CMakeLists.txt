# observer/bsom: the paper's backup model with the vision feedback of Algorithm 1
# (Sec. IV-C). The helpers it shares with the filter plug-ins (measurement checks, the
# moving-average engine, nested components) live in core/plugin_kit.
clothmpc_add_plugin(observer bsom SOURCES src/bsom_observer.cc
  LINK clothmpc::plugin_kit clothmpc::mesh)

if(CLOTHMPC_BUILD_TESTS)
  # Algorithm 1 case by case, through the host's loader and its nested-component services
  # (not the runner), with the real model/linear_com as the backup model.
  clothmpc_add_test(observer_bsom_test SOURCES tests/observer_bsom_test.cc
    LINK clothmpc::loader clothmpc::mesh clothmpc::common)
  target_compile_definitions(observer_bsom_test PRIVATE
    CLOTHMPC_BSOM_PLUGIN_PATH="$<TARGET_FILE:clothmpc_observer_bsom>"
    CLOTHMPC_EMA_PLUGIN_PATH="$<TARGET_FILE:clothmpc_observer_ema>"
    CLOTHMPC_NONE_PLUGIN_PATH="$<TARGET_FILE:clothmpc_observer_none>"
    CLOTHMPC_LINEAR_COM_PLUGIN_PATH="$<TARGET_FILE:clothmpc_model_linear_com>"
    CLOTHMPC_FEM_SOM_PLUGIN_PATH="$<TARGET_FILE:clothmpc_model_fem_som>")
  add_dependencies(observer_bsom_test clothmpc_observer_bsom clothmpc_observer_ema
    clothmpc_observer_none clothmpc_model_linear_com clothmpc_model_fem_som)
endif()
