# loader: plug-in discovery (search path), dlopen + ABI checks, typed component handles.
# Its fixture-driven tests live in tests/loader (they need tests/fixtures/bad_plugins).
clothmpc_add_package(loader SOURCES src/registry.cc src/components.cc src/host_services.cc
  PUBLIC clothmpc::sdk Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE clothmpc::common ${CMAKE_DL_LIBS})
