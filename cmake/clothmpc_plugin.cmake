# clothmpc_add_plugin(<kind> <name> SOURCES ... [LINK ...]
#                     [CORE_SOURCES ... [CORE_LINK ...] [CORE_PRIVATE_LINK ...]] [NO_INSTALL])
#
# Builds the plug-in `<kind>/<name>` as a MODULE shared library named
# libclothmpc_<kind>_<name>.so with the boundary rules of the SDK: hidden visibility, no
# undefined symbols, static dependencies kept private, the project's warnings. With
# CORE_SOURCES it also builds the plug-in's core library clothmpc_<kind>_<name>_core (static,
# position-independent, hidden), which the plug-in links and its tests and benchmarks may link
# too. Used by clothmpc itself and, installed with find_package(clothmpc), by third-party
# plug-ins.
#
# Dependencies run one way (docs/architecture.md): a plug-in and its core link only the SDK
# (clothmpc::sdk), the plug-in kit (clothmpc::plugin_kit), clothmpc::mesh, clothmpc::ros_msgs
# (the message layouts of the ROS-facing plug-ins), their own core library and third-party
# targets. Any other clothmpc target is a configure error.
include_guard(GLOBAL)

if(NOT DEFINED CLOTHMPC_PLUGIN_OUTPUT_DIRECTORY)
  set(CLOTHMPC_PLUGIN_OUTPUT_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}")
endif()
if(NOT DEFINED CLOTHMPC_PLUGIN_INSTALL_DIR)
  set(CLOTHMPC_PLUGIN_INSTALL_DIR "lib/clothmpc/plugins")
endif()

# The project's warnings, in one place (also used by clothmpc's own packages and tests).
function(clothmpc_set_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wno-unused-parameter)
endfunction()

# Fails the configuration when `item`, linked by `target` of plug-in `plugin`, is a clothmpc
# target outside the plug-in's allowed dependencies.
function(_clothmpc_check_plugin_link plugin target item own_core)
  set(allowed clothmpc::sdk clothmpc_sdk clothmpc::plugin_kit clothmpc_plugin_kit
    clothmpc::mesh clothmpc_mesh clothmpc::ros_msgs clothmpc_ros_msgs ${own_core})
  if(item IN_LIST allowed)
    return()
  endif()
  if(item MATCHES "^clothmpc(::|_)")
    if(TARGET ${item})
      get_target_property(imported ${item} IMPORTED)
      if(imported AND NOT item MATCHES "^clothmpc::")
        return()  # a third-party import that happens to carry the prefix (e.g. a Bullet build)
      endif()
    endif()
    message(FATAL_ERROR "plug-in ${plugin}: ${target} links ${item}; a plug-in may link only "
      "clothmpc::sdk, clothmpc::plugin_kit, clothmpc::mesh, clothmpc::ros_msgs, its own core "
      "library (CORE_SOURCES) and third-party targets (dependencies run one way: the host "
      "loads plug-ins, plug-ins do not link the host)")
  endif()
endfunction()

function(clothmpc_add_plugin kind name)
  cmake_parse_arguments(ARG "NO_INSTALL" "" "SOURCES;LINK;CORE_SOURCES;CORE_LINK;CORE_PRIVATE_LINK" ${ARGN})
  set(target clothmpc_${kind}_${name})
  set(core "")
  if(ARG_CORE_SOURCES)
    set(core ${target}_core)
    foreach(item IN LISTS ARG_CORE_LINK ARG_CORE_PRIVATE_LINK)
      _clothmpc_check_plugin_link("${kind}/${name}" ${core} "${item}" "")
    endforeach()
    add_library(${core} STATIC ${ARG_CORE_SOURCES})
    target_include_directories(${core} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
    target_link_libraries(${core} PUBLIC clothmpc::sdk ${ARG_CORE_LINK}
      PRIVATE ${ARG_CORE_PRIVATE_LINK})
    set_target_properties(${core} PROPERTIES POSITION_INDEPENDENT_CODE ON
      CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
    target_compile_features(${core} PUBLIC cxx_std_17)
    clothmpc_set_warnings(${core})
  endif()
  foreach(item IN LISTS ARG_LINK)
    _clothmpc_check_plugin_link("${kind}/${name}" ${target} "${item}" "${core}")
  endforeach()
  add_library(${target} MODULE ${ARG_SOURCES})
  target_link_libraries(${target} PRIVATE clothmpc::sdk ${core} ${ARG_LINK})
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
  clothmpc_set_warnings(${target})
  if(NOT ARG_NO_INSTALL)
    install(TARGETS ${target} LIBRARY DESTINATION "${CLOTHMPC_PLUGIN_INSTALL_DIR}")
    # The shipped plug-ins, for targets that need every one of them (clothmpc_demo).
    set_property(GLOBAL APPEND PROPERTY CLOTHMPC_SHIPPED_PLUGINS ${target})
  endif()
endfunction()
