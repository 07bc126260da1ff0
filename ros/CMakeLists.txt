# catkin package ugv_ros: thin ROS 1 nodes over the project's core library.
# Built by scripts/build-ros.sh into build/ros (devel space build/ros/devel);
# the core build never needs ROS. UGV_CORE_BUILD_DIR points at a build of the
# core (target ugv_core), by default ../build.
cmake_minimum_required(VERSION 3.16)
project(ugv_ros)

# Debian's ROS 1 message headers do not compile as C++20 (std::allocator<void>::rebind),
# the core is C++20: nodes are C++17 and reach the core through src/core_bridge.h,
# and src/firmware_link.h, whose implementations are the only C++20 translation units
# (plus the tests' core_expected.cpp).
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_package(catkin REQUIRED COMPONENTS
  roscpp std_msgs geometry_msgs nav_msgs sensor_msgs message_filters rosbag message_generation
  tf2_ros visualization_msgs)

add_message_files(FILES APF_cmd.msg PWM_cmd.msg)
generate_messages(DEPENDENCIES std_msgs)
catkin_package(CATKIN_DEPENDS message_runtime roscpp std_msgs geometry_msgs nav_msgs sensor_msgs message_filters
  tf2_ros visualization_msgs)

# ---- the core library, from the project's own build --------------------------
get_filename_component(UGV_SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/.. ABSOLUTE)
set(UGV_CORE_BUILD_DIR ${UGV_SOURCE_DIR}/build CACHE PATH "Build directory of the core (contains lib/libugv_core.a)")
find_library(UGV_CORE_LIBRARY ugv_core PATHS ${UGV_CORE_BUILD_DIR}/lib NO_DEFAULT_PATH REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Ceres REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(fmt REQUIRED)
find_package(OpenSSL REQUIRED)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET matio)
find_package(PNG REQUIRED)  # the core reads occupancy-map images
# The firmware client and host I/O (UDP, signing key) for mavlink_bridge_node; the
# firmware itself is a separate process (build/bin/ugv-firmware), never linked.
find_library(UGV_CLIENT_LIBRARY ugv_client PATHS ${UGV_CORE_BUILD_DIR}/lib NO_DEFAULT_PATH REQUIRED)
find_library(UGV_IO_LIBRARY ugv_io PATHS ${UGV_CORE_BUILD_DIR}/lib NO_DEFAULT_PATH REQUIRED)
add_library(ugv_core STATIC IMPORTED)
set_target_properties(ugv_core PROPERTIES
  IMPORTED_LOCATION ${UGV_CORE_LIBRARY}
  INTERFACE_INCLUDE_DIRECTORIES ${UGV_SOURCE_DIR}/src
  INTERFACE_LINK_LIBRARIES "Eigen3::Eigen;fmt::fmt;yaml-cpp;nlohmann_json::nlohmann_json;Ceres::ceres;PkgConfig::MATIO;PNG::PNG;OpenSSL::Crypto;Threads::Threads")

# ROS headers are third-party: include them as system headers so the
# project's warnings-as-errors apply to our code only.
include_directories(SYSTEM ${catkin_INCLUDE_DIRS})
set(UGV_ROS_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Werror)

add_library(ugv_io STATIC IMPORTED)
set_target_properties(ugv_io PROPERTIES
  IMPORTED_LOCATION ${UGV_IO_LIBRARY}
  INTERFACE_LINK_LIBRARIES "ugv_core")
add_library(ugv_client STATIC IMPORTED)
set_target_properties(ugv_client PROPERTIES
  IMPORTED_LOCATION ${UGV_CLIENT_LIBRARY}
  INTERFACE_LINK_LIBRARIES "ugv_io;ugv_core;Threads::Threads")

# The C++20 side of the seams: core_bridge.cpp (GNC) and firmware_link.cpp (MAVLink).
add_library(ugv_bridge STATIC src/core_bridge.cpp src/firmware_link.cpp)
set_target_properties(ugv_bridge PROPERTIES CXX_STANDARD 20)
target_include_directories(ugv_bridge PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(ugv_bridge PRIVATE ugv_client ugv_io ugv_core)
target_compile_options(ugv_bridge PRIVATE ${UGV_ROS_WARNINGS})

add_library(ugv_ros_common INTERFACE)
target_include_directories(ugv_ros_common INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/src ${CATKIN_DEVEL_PREFIX}/include)
target_link_libraries(ugv_ros_common INTERFACE ugv_bridge ugv_client ugv_io ugv_core ${catkin_LIBRARIES})

set(UGV_ROS_NODES apf_node smc_node ekf_node plant_node mavlink_bridge_node markers_node)
foreach(node IN LISTS UGV_ROS_NODES)
  add_executable(${node} src/${node}.cpp)
  target_link_libraries(${node} ugv_ros_common)
  target_compile_options(${node} PRIVATE ${UGV_ROS_WARNINGS})
  add_dependencies(${node} ${PROJECT_NAME}_generate_messages_cpp)
endforeach()

# joy_teleop_node: sensor_msgs/Joy drives the firmware by hand through the core's
# teleop layer (libugv_teleop: gamepad mapping, driver, teleop session; libevdev).
# joy_link.cpp is its C++20 seam.
pkg_check_modules(LIBEVDEV REQUIRED IMPORTED_TARGET libevdev)
find_library(UGV_TELEOP_LIBRARY ugv_teleop PATHS ${UGV_CORE_BUILD_DIR}/lib NO_DEFAULT_PATH REQUIRED)
add_library(ugv_teleop STATIC IMPORTED)
set_target_properties(ugv_teleop PROPERTIES
  IMPORTED_LOCATION ${UGV_TELEOP_LIBRARY}
  INTERFACE_LINK_LIBRARIES "ugv_client;ugv_io;ugv_core;PkgConfig::LIBEVDEV")
add_library(ugv_joy_link STATIC src/joy_link.cpp)
set_target_properties(ugv_joy_link PROPERTIES CXX_STANDARD 20)
target_include_directories(ugv_joy_link PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(ugv_joy_link PRIVATE ugv_teleop ugv_client ugv_io ugv_core)
target_compile_options(ugv_joy_link PRIVATE ${UGV_ROS_WARNINGS})
add_executable(joy_teleop_node src/joy_teleop_node.cpp)
target_link_libraries(joy_teleop_node ugv_joy_link ugv_teleop ugv_ros_common)
target_compile_options(joy_teleop_node PRIVATE ${UGV_ROS_WARNINGS})

# add_rostest run through scripts/rostest_env.py: PORTS names launch arguments that
# each get a free loopback UDP port at test time (reserved until the test ends, so
# concurrent runs in other build directories never share one); XVFB gives the
# test an X display of its own (or skip:=REASON when Xvfb, xwd or rviz is missing).
# The results file is named as add_rostest names it.
function(ugv_add_rostest file)
  cmake_parse_arguments(_t "XVFB" "" "PORTS;ARGS;DEPENDENCIES" ${ARGN})
  get_filename_component(_file ${file} ABSOLUTE)
  file(RELATIVE_PATH _name ${PROJECT_SOURCE_DIR} ${_file})
  if(_t_ARGS)
    get_filename_component(_ext ${_name} EXT)
    get_filename_component(_name ${_name} NAME_WE)
    foreach(arg ${_t_ARGS})
      string(REPLACE ":=" "_" arg_string "${arg}")
      set(_name "${_name}__${arg_string}")
    endforeach()
    set(_name "${_name}${_ext}")
  endif()
  string(REPLACE "/" "_" _name ${_name})
  get_filename_component(_output ${_name} NAME_WE)
  set(_env "${PYTHON_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/rostest_env.py")
  if(_t_PORTS)
    string(REPLACE ";" "," _ports "${_t_PORTS}")
    string(APPEND _env " --ports ${_ports}")
  endif()
  if(_t_XVFB)
    string(APPEND _env " --xvfb")
  endif()
  string(REPLACE ";" " " _args "${_t_ARGS}")
  set(cmd "${_env} -- ${PYTHON_EXECUTABLE} /usr/bin/rostest --pkgdir=${PROJECT_SOURCE_DIR} --package=${PROJECT_NAME} --results-filename ${_output}.xml --results-base-dir \"${CATKIN_TEST_RESULTS_DIR}\" ${_file} ${_args}")
  catkin_run_tests_target("rostest" ${_name} "rostest-${_output}.xml" COMMAND ${cmd} DEPENDENCIES ${_t_DEPENDENCIES})
endfunction()

if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  find_package(GTest REQUIRED)
  add_library(ugv_core_expected STATIC test/core_expected.cpp)
  set_target_properties(ugv_core_expected PROPERTIES CXX_STANDARD 20)
  target_include_directories(ugv_core_expected PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR}/test)
  target_link_libraries(ugv_core_expected PRIVATE ugv_core)
  target_compile_options(ugv_core_expected PRIVATE ${UGV_ROS_WARNINGS})
  find_package(ZLIB REQUIRED)  # the PNG of rviz_screenshot_test
  foreach(t smc_equivalence apf_equivalence mission_monitor bag_readback bridge_flow tf_markers rviz_screenshot map_plan)
    add_executable(${t}_test EXCLUDE_FROM_ALL test/${t}.cpp)
    target_link_libraries(${t}_test ugv_core_expected ugv_ros_common GTest::gtest)
    add_dependencies(${t}_test ${PROJECT_NAME}_generate_messages_cpp)
    target_compile_options(${t}_test PRIVATE ${UGV_ROS_WARNINGS})
    add_dependencies(tests ${t}_test)
  endforeach()
  target_link_libraries(rviz_screenshot_test ZLIB::ZLIB)
  # The MAVLink tap of bridge_flow_test: C++20, the project's decoder and UDP socket.
  add_library(ugv_mavlink_tap STATIC EXCLUDE_FROM_ALL test/mavlink_tap.cpp)
  set_target_properties(ugv_mavlink_tap PROPERTIES CXX_STANDARD 20)
  target_include_directories(ugv_mavlink_tap PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/test)
  target_link_libraries(ugv_mavlink_tap PRIVATE ugv_io ugv_core Threads::Threads)
  target_compile_options(ugv_mavlink_tap PRIVATE ${UGV_ROS_WARNINGS})
  target_link_libraries(bridge_flow_test ugv_mavlink_tap)
  foreach(c smc smc-listing pid)
    string(REPLACE "-" "_" name ${c})
    add_rostest(test/smc_equivalence.test ARGS controller:=${c} name:=${name})
  endforeach()
  add_rostest(test/apf_equivalence.test)
  add_rostest(test/mission_real.test)
  # Through the firmware (build/bin/ugv-firmware, built by scripts/build-ros.sh), on
  # UDP ports of their own (scripts/rostest_env.py).
  ugv_add_rostest(test/bridge_flow.test PORTS fw_port bridge_port tap_fw_port tap_bridge_port)
  ugv_add_rostest(test/mission_firmware.test PORTS fw_port bridge_port)
  # Visualisation: ekf_node's TF and markers_node (no plant); RViz under an Xvfb of its own.
  add_rostest(test/tf_markers.test)
  # apf_node's /map and /plan with the maze map.
  add_rostest(test/map_plan.test)
  file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/test_screenshots)
  ugv_add_rostest(test/rviz_screenshot.test XVFB ARGS screenshot:=${CMAKE_BINARY_DIR}/test_screenshots/rviz.png)
  file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/test_bags)
  add_rostest(test/bag_readback.test ARGS bag:=${CMAKE_BINARY_DIR}/test_bags/readback.bag)
  # sensor_msgs/Joy drives joy_teleop_node against the real firmware.
  add_executable(joy_teleop_test EXCLUDE_FROM_ALL test/joy_teleop.cpp)
  target_link_libraries(joy_teleop_test ugv_ros_common GTest::gtest)
  target_compile_options(joy_teleop_test PRIVATE ${UGV_ROS_WARNINGS})
  add_dependencies(tests joy_teleop_test)
  ugv_add_rostest(test/joy_teleop.test PORTS fw_port node_port)
endif()
