# Reading ROS 1 bags (ugv import rosbag), through Debian's rosbag_storage library.
# Optional: built only when the library and the message headers it needs are
# installed (scripts/install-deps.sh installs them); the core and the other
# layers never need ROS.
find_path(UGV_ROSBAG_INCLUDE_DIR rosbag/bag.h)
find_path(UGV_SENSOR_MSGS_INCLUDE_DIR sensor_msgs/JointState.h)
find_path(UGV_NAV_MSGS_INCLUDE_DIR nav_msgs/Odometry.h)
find_path(UGV_STD_MSGS_INCLUDE_DIR std_msgs/Header.h)
# rosbag/bag.h includes pluginlib -> class_loader -> rcpputils -> rcutils, which
# Debian installs one level down (their CMake configs need ament, so no find_package).
find_path(UGV_PLUGINLIB_INCLUDE_DIR pluginlib/class_loader.hpp PATH_SUFFIXES pluginlib)
find_path(UGV_CLASS_LOADER_INCLUDE_DIR class_loader/class_loader.hpp PATH_SUFFIXES class_loader)
find_path(UGV_RCPPUTILS_INCLUDE_DIR rcpputils/shared_library.hpp PATH_SUFFIXES rcpputils)
find_path(UGV_RCUTILS_INCLUDE_DIR rcutils/types.h PATH_SUFFIXES rcutils)
find_path(UGV_AMENT_INDEX_INCLUDE_DIR ament_index_cpp/get_package_prefix.hpp PATH_SUFFIXES ament_index_cpp)
find_library(UGV_ROSBAG_STORAGE_LIB rosbag_storage)
find_library(UGV_ROSCPP_SERIALIZATION_LIB roscpp_serialization)
find_library(UGV_ROSTIME_LIB rostime)
find_library(UGV_CPP_COMMON_LIB cpp_common)
find_library(UGV_CONSOLE_BRIDGE_LIB console_bridge)
set(UGV_ROSBAG_FOUND TRUE)
foreach(v UGV_ROSBAG_INCLUDE_DIR UGV_SENSOR_MSGS_INCLUDE_DIR UGV_NAV_MSGS_INCLUDE_DIR UGV_STD_MSGS_INCLUDE_DIR
          UGV_PLUGINLIB_INCLUDE_DIR UGV_CLASS_LOADER_INCLUDE_DIR UGV_RCPPUTILS_INCLUDE_DIR UGV_RCUTILS_INCLUDE_DIR
          UGV_AMENT_INDEX_INCLUDE_DIR UGV_ROSBAG_STORAGE_LIB
          UGV_ROSCPP_SERIALIZATION_LIB UGV_ROSTIME_LIB UGV_CPP_COMMON_LIB UGV_CONSOLE_BRIDGE_LIB)
  if(NOT ${v})
    set(UGV_ROSBAG_FOUND FALSE)
  endif()
endforeach()
if(NOT UGV_ROSBAG_FOUND)
  message(STATUS "ugv_rosbag: ROS 1 bag library not found; 'ugv import rosbag' will say so "
                 "(install librosbag-storage-dev libsensor-msgs-dev libnav-msgs-dev)")
  return()
endif()
message(STATUS "ugv_rosbag: reading ROS 1 bags with ${UGV_ROSBAG_STORAGE_LIB}")
# ROS 1's generated message headers use std::allocator<void>::rebind, gone in C++20:
# the files that include them (bag_reader.cpp, and the tests' bag writer) are C++17
# and see ROS; the rest of the layer is C++20 and sees only bag_reader.h.
# ugv_ros1: the ROS headers (as system headers: their warnings are not ours) and libraries.
add_library(ugv_ros1 INTERFACE)
target_include_directories(ugv_ros1 SYSTEM INTERFACE ${UGV_ROSBAG_INCLUDE_DIR} ${UGV_SENSOR_MSGS_INCLUDE_DIR}
                           ${UGV_NAV_MSGS_INCLUDE_DIR} ${UGV_STD_MSGS_INCLUDE_DIR} ${UGV_PLUGINLIB_INCLUDE_DIR}
                           ${UGV_CLASS_LOADER_INCLUDE_DIR} ${UGV_RCPPUTILS_INCLUDE_DIR} ${UGV_RCUTILS_INCLUDE_DIR}
                           ${UGV_AMENT_INDEX_INCLUDE_DIR})
target_link_libraries(ugv_ros1 INTERFACE ${UGV_ROSBAG_STORAGE_LIB} ${UGV_ROSCPP_SERIALIZATION_LIB} ${UGV_ROSTIME_LIB}
                      ${UGV_CPP_COMMON_LIB} ${UGV_CONSOLE_BRIDGE_LIB})

add_library(ugv_rosbag_reader STATIC bag_reader.cpp)
set_target_properties(ugv_rosbag_reader PROPERTIES CXX_STANDARD 17)
target_include_directories(ugv_rosbag_reader PUBLIC ${CMAKE_SOURCE_DIR}/src)
target_link_libraries(ugv_rosbag_reader PUBLIC ugv_ros1 PRIVATE fmt::fmt ugv_warnings)

add_library(ugv_rosbag STATIC bag_import.cpp bag_records.cpp)
target_link_libraries(ugv_rosbag PUBLIC ugv_core PRIVATE ugv_rosbag_reader ugv_warnings)
target_compile_definitions(ugv_rosbag PUBLIC UGV_HAVE_ROSBAG=1)
