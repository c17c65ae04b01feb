# app: the `clothmpc` command-line host (build/bin/clothmpc).
add_executable(clothmpc src/main.cc)
target_link_libraries(clothmpc PRIVATE clothmpc::runner clothmpc::config clothmpc::loader clothmpc::common)
clothmpc_set_warnings(clothmpc)
# Plug-ins use only their own copies of what they link; the host must not re-export symbols.
install(TARGETS clothmpc RUNTIME DESTINATION bin)
