# The firmware core for Cortex-M4F (docs/firmware.md, "Microcontroller build"):
# a separate CMake project with the toolchain file cmake/arm-none-eabi.cmake,
# built by scripts/build-mcu.sh (the host project drives it when the toolchain
# is installed). Only the firmware core's sources are compiled, not the project.
cmake_minimum_required(VERSION 3.25)
project(ugv_mcu LANGUAGES C CXX ASM)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE MinSizeRel CACHE STRING "Build type" FORCE)
endif()
get_filename_component(UGV_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/.. ABSOLUTE)

# Header-only Debian libraries (Eigen, fmt, nlohmann-json) without the rest of the
# host's /usr/include: a directory of links to exactly these.
set(sys ${CMAKE_BINARY_DIR}/include)
file(MAKE_DIRECTORY ${sys})
foreach(pair "Eigen=/usr/include/eigen3/Eigen" "fmt=/usr/include/fmt" "nlohmann=/usr/include/nlohmann")
  string(REPLACE "=" ";" kv ${pair})
  list(GET kv 0 name)
  list(GET kv 1 target)
  if(NOT EXISTS ${target})
    message(FATAL_ERROR "${target} missing: run scripts/install-deps.sh")
  endif()
  file(CREATE_LINK ${target} ${sys}/${name} SYMBOLIC)
endforeach()

set(warnings -Wall -Wextra -Wpedantic -Wshadow -Werror -Wno-psabi)
add_library(mcu_options INTERFACE)
target_include_directories(mcu_options INTERFACE ${UGV_ROOT}/src ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(mcu_options SYSTEM INTERFACE ${sys})
target_compile_definitions(mcu_options INTERFACE UGV_BARE_METAL FMT_HEADER_ONLY FMT_STATIC_THOUSANDS_SEPARATOR
  JSON_NOEXCEPTION EIGEN_NO_DEBUG EIGEN_DONT_ALIGN_STATICALLY NDEBUG UGV_SOURCE_DIR="")
target_compile_options(mcu_options INTERFACE $<$<COMPILE_LANGUAGE:CXX>:${warnings}>)

# The firmware core: the same sources as the host's ugv_firmware core and the
# MAVLink codec (src/ugv/firmware/*.cpp, src/ugv/mavlink/*.cpp), plus the
# magnetometer fit it uses.
set(src ${UGV_ROOT}/src/ugv)
add_library(ugv_mcu_core STATIC
  ${src}/firmware/commander.cpp ${src}/firmware/firmware.cpp ${src}/firmware/fsm.cpp
  ${src}/firmware/logger.cpp ${src}/firmware/shell.cpp ${src}/firmware/ram_storage.cpp
  ${src}/firmware/lockstep.cpp
  ${src}/firmware/actuation.cpp ${src}/firmware/calibration_file.cpp
  ${src}/firmware/command_handler.cpp ${src}/firmware/jitter_monitor.cpp
  ${src}/firmware/link_port.cpp ${src}/firmware/mag_calibrator.cpp ${src}/firmware/outbox.cpp
  ${src}/firmware/sensing.cpp ${src}/firmware/telemetry.cpp
  ${src}/mavlink/frame.cpp ${src}/mavlink/link.cpp ${src}/mavlink/messages.cpp
  ${src}/mavlink/sha256.cpp ${src}/mavlink/signing.cpp
  ${src}/navigation/mag_calibration.cpp)
target_link_libraries(ugv_mcu_core PUBLIC mcu_options)
# The digital twin as simulated hardware (emulated board only).
add_library(ugv_mcu_twin STATIC ${src}/model/twin.cpp ${src}/model/kinematics.cpp ${src}/firmware/twin_devices.cpp)
target_link_libraries(ugv_mcu_twin PUBLIC mcu_options)
# The reset handler calls main, which ISO C++ forbids and a C runtime does.
set_source_files_properties(common/startup.cpp PROPERTIES COMPILE_OPTIONS -Wno-pedantic)
add_library(ugv_mcu_runtime STATIC common/startup.cpp common/runtime.cpp common/scheduler.cpp
  common/uart_link.cpp common/mcu_hal.cpp)
target_link_libraries(ugv_mcu_runtime PUBLIC mcu_options)

function(ugv_mcu_image name linker_script)
  add_executable(${name} ${ARGN})
  set_target_properties(${name} PROPERTIES SUFFIX ".elf")
  # Whole-archive runtime: the vector table and the handlers are found by the linker script.
  target_link_libraries(${name} PRIVATE -Wl,--whole-archive ugv_mcu_runtime -Wl,--no-whole-archive
    ugv_mcu_core mcu_options)
  target_link_options(${name} PRIVATE -T${linker_script} -L${CMAKE_CURRENT_SOURCE_DIR}/common
    -Wl,--wrap=malloc -Wl,-Map=${CMAKE_BINARY_DIR}/${name}.map -Wl,--no-warn-rwx-segments)
  set_target_properties(${name} PROPERTIES LINK_DEPENDS "${linker_script};${CMAKE_CURRENT_SOURCE_DIR}/common/sections.ld")
  add_custom_command(TARGET ${name} POST_BUILD
    COMMAND ${CMAKE_SIZE} -A ${name}.elf > ${name}.size
    COMMAND ${CMAKE_OBJCOPY} -O binary ${name}.elf ${name}.bin
    WORKING_DIRECTORY ${CMAKE_BINARY_DIR} VERBATIM)
endfunction()

# QEMU mps2-an386: the firmware on the twin (simulation in hardware).
ugv_mcu_image(ugv_fw_mps2 ${CMAKE_CURRENT_SOURCE_DIR}/mps2/mps2.ld mps2/board_mps2.cpp mps2/sih_main.cpp)
target_link_libraries(ugv_fw_mps2 PRIVATE ugv_mcu_twin)

# QEMU mps2-an386: the lockstep replay of a recorded stream (docs/firmware.md, "Lockstep check").
ugv_mcu_image(ugv_lockstep_mps2 ${CMAKE_CURRENT_SOURCE_DIR}/mps2/mps2.ld mps2/board_mps2.cpp mps2/lockstep_main.cpp)

# NXP FRDM-K64F: the board-support layer (compiled and linked; untested on hardware).
ugv_mcu_image(ugv_fw_k64f ${CMAKE_CURRENT_SOURCE_DIR}/k64f/k64f.ld k64f/board_k64f.cpp)
