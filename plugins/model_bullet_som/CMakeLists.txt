# model/bullet_som: a Bullet soft-body cloth as the simulation-oriented model (SOM, paper
# Sec. IV-B). The Bullet code is a static PIC library that the plug-in, its tests and its
# benchmark link.
#
# Bullet comes from Debian (libbullet-dev 3.24), which ships a single- and a double-precision
# build side by side. The double one (BulletConfig-float64.cmake, libraries *-float64,
# -DBT_USE_DOUBLE_PRECISION) is required: states and grasps must round-trip exactly.
find_package(Bullet REQUIRED CONFIGS BulletConfig-float64.cmake)
if(NOT BULLET_DEFINITIONS MATCHES "BT_USE_DOUBLE_PRECISION")
  message(FATAL_ERROR "model/bullet_som needs the double-precision Bullet (BulletConfig-float64.cmake); found BULLET_DEFINITIONS = '${BULLET_DEFINITIONS}'")
endif()
# BulletConfig gives paths relative to BULLET_ROOT_DIR; resolve the four libraries the soft
# body needs into one imported target.
set(clothmpc_bullet_libs "")
foreach(lib BulletSoftBody BulletDynamics BulletCollision LinearMath)
  find_library(CLOTHMPC_BULLET_${lib}_LIBRARY NAMES ${lib}-float64
    PATHS "${BULLET_ROOT_DIR}/${BULLET_LIBRARY_DIRS}" NO_DEFAULT_PATH REQUIRED)
  list(APPEND clothmpc_bullet_libs "${CLOTHMPC_BULLET_${lib}_LIBRARY}")
endforeach()
if(NOT TARGET clothmpc_bullet_float64)
  add_library(clothmpc_bullet_float64 INTERFACE IMPORTED)
  target_include_directories(clothmpc_bullet_float64 SYSTEM INTERFACE
    "${BULLET_ROOT_DIR}/${BULLET_INCLUDE_DIR}")
  target_compile_definitions(clothmpc_bullet_float64 INTERFACE BT_USE_DOUBLE_PRECISION)
  target_link_libraries(clothmpc_bullet_float64 INTERFACE ${clothmpc_bullet_libs})
endif()

clothmpc_add_plugin(model bullet_som SOURCES src/bullet_som_plugin.cc
  CORE_SOURCES src/bullet_cloth.cc
  CORE_LINK clothmpc::mesh Eigen3::Eigen
  CORE_PRIVATE_LINK clothmpc_bullet_float64)

if(CLOTHMPC_BUILD_TESTS)
  clothmpc_add_plugin_test(model_bullet_som_test
    PLUGIN clothmpc_model_bullet_som PATH_MACRO CLOTHMPC_BULLET_SOM_PLUGIN_PATH
    SOURCES tests/bullet_som_test.cc LINK clothmpc_model_bullet_som_core clothmpc::test_support)
endif()

if(CLOTHMPC_BUILD_BENCHMARKS)
  clothmpc_add_plugin_benchmark(model_bullet_som_benchmark
    SOURCES benchmarks/bullet_som_benchmark.cc LINK clothmpc_model_bullet_som_core)
endif()
