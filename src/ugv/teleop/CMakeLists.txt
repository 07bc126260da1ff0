# Manual driving (the teleop layer): the session of `ugv teleop` over the firmware
# client, and the gamepad: libevdev devices and recorded event streams, mappings,
# the driver. On the client and io layers; the CLI and the ROS joy node use it.
pkg_check_modules(LIBEVDEV REQUIRED IMPORTED_TARGET libevdev)
file(GLOB teleop_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(ugv_teleop STATIC ${teleop_sources})
target_link_libraries(ugv_teleop PUBLIC ugv_client ugv_core PkgConfig::LIBEVDEV PRIVATE ugv_warnings)
