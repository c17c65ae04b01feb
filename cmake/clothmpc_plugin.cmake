# clothmpc_add_plugin(<kind> <name> SOURCES ... [LINK ...])
#
# Builds the plug-in `<kind>/<name>` as a MODULE shared library named
# libclothmpc_<kind>_<name>.so with the boundary rules of the SDK: hidden visibility, no
# undefined symbols, static dependencies kept private. Used by clothmpc itself and, installed
# with find_package(clothmpc), by third-party plug-ins.
include_guard(GLOBAL)

if(NOT DEFINED CLOTHMPC_PLUGIN_OUTPUT_DIRECTORY)
  set(CLOTHMPC_PLUGIN_OUTPUT_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}")
endif()
if(NOT DEFINED CLOTHMPC_PLUGIN_INSTALL_DIR)
  set(CLOTHMPC_PLUGIN_INSTALL_DIR "lib/clothmpc/plugins")
endif()

function(clothmpc_add_plugin kind name)
  cmake_parse_arguments(ARG "NO_INSTALL" "" "SOURCES;LINK" ${ARGN})
  set(target clothmpc_${kind}_${name})
  add_library(${target} MODULE ${ARG_SOURCES})
  target_link_libraries(${target} PRIVATE clothmpc::sdk ${ARG_LINK})
  set_target_properties(${target} PROPERTIES
    PREFIX "lib"
    OUTPUT_NAME "clothmpc_${kind}_${name}"
    CXX_VISIBILITY_PRESET hidden
    C_VISIBILITY_PRESET hidden
    VISIBILITY_INLINES_HIDDEN ON
    POSITION_INDEPENDENT_CODE ON
    LIBRARY_OUTPUT_DIRECTORY "${CLOTHMPC_PLUGIN_OUTPUT_DIRECTORY}")
  target_compile_features(${target} PRIVATE cxx_std_17)
  target_link_options(${target} PRIVATE "LINKER:--no-undefined" "LINKER:--exclude-libs,ALL")
  if(NOT ARG_NO_INSTALL)
    install(TARGETS ${target} LIBRARY DESTINATION "${CLOTHMPC_PLUGIN_INSTALL_DIR}")
    # The shipped plug-ins, for targets that need every one of them (clothmpc_demo).
    set_property(GLOBAL APPEND PROPERTY CLOTHMPC_SHIPPED_PLUGINS ${target})
  endif()
endfunction()
