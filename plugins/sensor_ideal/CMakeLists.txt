clothmpc_add_plugin(sensor ideal SOURCES src/sensor_ideal.cc LINK clothmpc::mesh)
