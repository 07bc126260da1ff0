# The core library: math, models, sysid, guidance, navigation, control,
# simulation and the MAVLink codec. It depends on no OS service beyond the
# C++ standard library and knows nothing of the firmware runtime, the
# companion process, ROS or the CLI, which are layers on top of it.
set(UGV_CORE_MODULES core model sysid guidance navigation control sim mavlink)
set(UGV_CORE_SOURCES)
foreach(module IN LISTS UGV_CORE_MODULES)
  # A module may have folders of its own (sysid/narx, sysid/greybox, ...).
  file(GLOB_RECURSE module_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/*.cpp)
  list(APPEND UGV_CORE_SOURCES ${module_sources})
endforeach()

add_library(ugv_core STATIC ${UGV_CORE_SOURCES})
# The Gram kernel is compiled for several vector widths that must give the same numbers
# (sysid/narx/gram.h): no fused multiply-add, which its AVX-512 version would otherwise get.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/sysid/narx/gram.cpp
  PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
target_include_directories(ugv_core PUBLIC ${CMAKE_SOURCE_DIR}/src)
target_link_libraries(ugv_core
  PUBLIC Eigen3::Eigen fmt::fmt yaml-cpp nlohmann_json::nlohmann_json Ceres::ceres
  PRIVATE ugv_warnings ugv_pagmo PkgConfig::MATIO ZLIB::ZLIB PNG::PNG Threads::Threads)
target_compile_definitions(ugv_core PUBLIC UGV_SOURCE_DIR="${UGV_SOURCE_DIR}")

# Runtime layers on top of the core, in dependency order: io (host sockets) ->
# client (the firmware client) and firmware -> companion, teleop (manual driving)
# on the client; rosbag (reading ROS 1 bags, only when ROS's bag library is
# installed) on the core alone. Each folder appears when it has sources.
# A layer with its own CMakeLists.txt defines target ugv_<layer> itself.
foreach(layer io client teleop firmware companion rosbag)
  file(GLOB layer_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${layer}/*.cpp)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${layer}/CMakeLists.txt)
    add_subdirectory(${layer})
  elseif(layer_sources)
    add_library(ugv_${layer} STATIC ${layer_sources})
    target_link_libraries(ugv_${layer} PUBLIC ugv_core Threads::Threads PRIVATE ugv_warnings)
  endif()
endforeach()
