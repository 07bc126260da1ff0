# test_teleop: the key decoding of `ugv teleop` (apps/ugv/teleop_keys.cpp, which
# lives with the CLI and is compiled in here) and end-to-end runs of the real
# `ugv teleop` against the real `ugv-firmware` on loopback UDP (scripted input,
# SIGKILL failsafe, and a real terminal through tmux), and `ugv record --firmware` /
# `ugv import firmware-logs` against the real firmware.
file(GLOB teleop_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(test_teleop ${teleop_test_sources} ${UGV_SOURCE_DIR}/apps/ugv/teleop_keys.cpp)
target_include_directories(test_teleop PRIVATE ${UGV_SOURCE_DIR}/apps/ugv)
target_link_libraries(test_teleop PRIVATE ugv_core ugv_firmware ugv_teleop GTest::gtest_main GTest::gmock ugv_warnings)
target_compile_definitions(test_teleop PRIVATE UGV_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
# The end-to-end tests run these binaries.
add_dependencies(test_teleop ugv ugv-firmware)
gtest_discover_tests(test_teleop DISCOVERY_TIMEOUT 60 PROPERTIES LABELS teleop RUN_SERIAL TRUE)
