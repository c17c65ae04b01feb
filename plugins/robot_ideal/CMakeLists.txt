clothmpc_add_plugin(robot ideal SOURCES src/robot_ideal.cc)
