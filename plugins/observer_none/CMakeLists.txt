clothmpc_add_plugin(observer none SOURCES src/observer_none.cc LINK Eigen3::Eigen)
