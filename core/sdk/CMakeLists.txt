# The plug-in SDK: the C ABI and the header-only C++ adapter. All a third party needs.
add_library(clothmpc_sdk INTERFACE)
add_library(clothmpc::sdk ALIAS clothmpc_sdk)
target_include_directories(clothmpc_sdk INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(clothmpc_sdk INTERFACE nlohmann_json::nlohmann_json)
target_compile_features(clothmpc_sdk INTERFACE cxx_std_17)
set_target_properties(clothmpc_sdk PROPERTIES EXPORT_NAME sdk)
install(TARGETS clothmpc_sdk EXPORT clothmpcTargets)
install(DIRECTORY include/ DESTINATION include)

if(CLOTHMPC_BUILD_TESTS)
  clothmpc_add_test(sdk_options_test SOURCES tests/options_test.cc LINK clothmpc::sdk)
  clothmpc_add_test(sdk_adapters_test SOURCES tests/adapters_test.cc LINK clothmpc::sdk)
endif()
