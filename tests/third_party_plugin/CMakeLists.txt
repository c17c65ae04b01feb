# A plug-in written outside the clothmpc tree, against the installed SDK only: exactly what
# docs/plugin-guide.md tells a newcomer to do.
cmake_minimum_required(VERSION 3.22)
project(rigid_sheet_plugin LANGUAGES CXX)

find_package(clothmpc 0.1 REQUIRED)   # the SDK, the plug-in kit, clothmpc_add_plugin()

clothmpc_add_plugin(model rigid_sheet SOURCES src/rigid_sheet.cc LINK clothmpc::plugin_kit)
