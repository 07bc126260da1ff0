# ugv import rosbag (src/ugv/rosbag): bags written here with ROS's own bag library,
# then imported. Only when the layer is built (ROS's bag library installed).
if(NOT TARGET ugv_rosbag)
  message(STATUS "tests/rosbag: skipped (no ugv_rosbag)")
  return()
endif()
# The bag writer includes ROS message headers, which are C++17 (see src/ugv/rosbag).
add_library(rosbag_test_writer STATIC bag_writer.cpp)
set_target_properties(rosbag_test_writer PROPERTIES CXX_STANDARD 17)
target_include_directories(rosbag_test_writer PUBLIC ${UGV_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rosbag_test_writer PUBLIC ugv_ros1 PRIVATE ugv_warnings OpenSSL::Crypto)

add_executable(test_rosbag rosbag_import_test.cpp bag_decode_test.cpp)
target_link_libraries(test_rosbag PRIVATE ugv_rosbag rosbag_test_writer GTest::gtest_main GTest::gmock ugv_warnings)
target_compile_definitions(test_rosbag PRIVATE UGV_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
add_dependencies(test_rosbag ugv)
gtest_discover_tests(test_rosbag DISCOVERY_TIMEOUT 60 PROPERTIES LABELS rosbag)
