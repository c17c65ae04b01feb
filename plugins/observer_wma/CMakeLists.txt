# observer/wma: weighted moving average (paper Sec. IV-C); engine in core/plugin_kit,
# tests in observer_ema/tests (observer_filters_test).
clothmpc_add_plugin(observer wma SOURCES src/observer_wma.cc LINK clothmpc::plugin_kit)
