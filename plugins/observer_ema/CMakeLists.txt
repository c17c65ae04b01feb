# observer/ema: the exponential moving average of the real setup (paper eq. 4_filtereq).
# The engine is shared with observer/sma and observer/wma (core/plugin_kit).
clothmpc_add_plugin(observer ema SOURCES src/observer_ema.cc LINK clothmpc::plugin_kit)

if(CLOTHMPC_BUILD_TESTS)
  # The three filters on hand-made sequences, through their C vtables (loaded by the host's
  # loader).
  clothmpc_add_test(observer_filters_test SOURCES tests/observer_filters_test.cc
    LINK clothmpc::loader clothmpc::common)
  target_compile_definitions(observer_filters_test PRIVATE
    CLOTHMPC_EMA_PLUGIN_PATH="$<TARGET_FILE:clothmpc_observer_ema>"
    CLOTHMPC_SMA_PLUGIN_PATH="$<TARGET_FILE:clothmpc_observer_sma>"
    CLOTHMPC_WMA_PLUGIN_PATH="$<TARGET_FILE:clothmpc_observer_wma>")
  add_dependencies(observer_filters_test clothmpc_observer_ema clothmpc_observer_sma
    clothmpc_observer_wma)
endif()
