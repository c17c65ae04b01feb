# observer/sma: simple moving average (paper Sec. IV-C); engine in observer_bsom/include, tests
# in observer_ema/tests (observer_filters_test).
clothmpc_add_plugin(observer sma SOURCES src/observer_sma.cc LINK clothmpc::observer_common)
clothmpc_set_warnings(clothmpc_observer_sma)
