# The Cortex-M4F firmware images and their tests (docs/firmware.md,
# "Microcontroller build"). With Debian's arm-none-eabi toolchain and QEMU
# installed, every build also builds mcu/ (a separate CMake project for the
# target, only the firmware core's sources) into <build>/mcu.
option(UGV_BUILD_MCU "Build the Cortex-M4F images and run their tests (when the toolchain is installed)" ON)
if(NOT UGV_BUILD_MCU)
  return()
endif()
find_program(UGV_ARM_GXX arm-none-eabi-g++)
find_program(UGV_QEMU_ARM qemu-system-arm)
if(NOT UGV_ARM_GXX OR NOT UGV_QEMU_ARM)
  message(STATUS "Cortex-M4F images and their tests off: arm-none-eabi-g++ or qemu-system-arm missing "
                 "(scripts/install-deps.sh installs them)")
  return()
endif()
include(ExternalProject)
set(launcher)
if(CMAKE_CXX_COMPILER_LAUNCHER)
  set(launcher -DCMAKE_CXX_COMPILER_LAUNCHER=${CMAKE_CXX_COMPILER_LAUNCHER}
               -DCMAKE_C_COMPILER_LAUNCHER=${CMAKE_CXX_COMPILER_LAUNCHER})
endif()
ExternalProject_Add(ugv_mcu_images
  SOURCE_DIR ${UGV_SOURCE_DIR}/mcu
  BINARY_DIR ${CMAKE_BINARY_DIR}/mcu
  CMAKE_ARGS -DCMAKE_TOOLCHAIN_FILE=${UGV_SOURCE_DIR}/mcu/cmake/arm-none-eabi.cmake ${launcher}
  INSTALL_COMMAND ""
  BUILD_ALWAYS ON
  BUILD_BYPRODUCTS ${CMAKE_BINARY_DIR}/mcu/ugv_fw_mps2.elf ${CMAKE_BINARY_DIR}/mcu/ugv_fw_k64f.elf
                   ${CMAKE_BINARY_DIR}/mcu/ugv_lockstep_mps2.elf)

add_test(NAME Mcu.ImagesFitTheFootprintGoals
  COMMAND /usr/bin/python3 ${UGV_SOURCE_DIR}/scripts/mcu-footprint.py ${CMAKE_BINARY_DIR}/mcu --check)
set_tests_properties(Mcu.ImagesFitTheFootprintGoals PROPERTIES LABELS mcu)

# The emulated board end to end: the companion drives the real mission through the
# emulated UART, and killing the companion triggers the link-loss failsafe. Real time:
# run alone (RUN_SERIAL); QEMU runs at a raised priority (docs/sitl.md has the
# measurements under load). Label `emulated`: `ctest -L emulated` runs just these.
set(check ${CMAKE_CURRENT_SOURCE_DIR}/check_sitl_json.py)
add_test(NAME Sitl.QemuRealMissionWithSmcReachesTheGoal
  COMMAND /usr/bin/python3 ${check} goal $<TARGET_FILE:ugv> sitl --firmware qemu --mission real --controller smc
          --json --no-plots --out ${CMAKE_BINARY_DIR}/tests/mcu/sitl_goal)
add_test(NAME Sitl.QemuCompanionKilledStopsTheMotorsByTheLinkFailsafe
  COMMAND /usr/bin/python3 ${check} failsafe $<TARGET_FILE:ugv> sitl --firmware qemu --mission real --controller smc
          --json --no-plots --kill-companion-after 7 --out ${CMAKE_BINARY_DIR}/tests/mcu/sitl_kill)
set_tests_properties(Sitl.QemuRealMissionWithSmcReachesTheGoal Sitl.QemuCompanionKilledStopsTheMotorsByTheLinkFailsafe
  PROPERTIES LABELS "sitl;system;mcu;emulated" RUN_SERIAL TRUE TIMEOUT 120)

# Lockstep check (docs/firmware.md, "Lockstep check"): the host build and the emulated
# board replay the same recorded stream (virtual time: independent of the machine's load).
add_test(NAME Mcu.LockstepHostAndEmulatedBoardAgree
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_lockstep.py $<TARGET_FILE:ugv-lockstep> ${UGV_QEMU_ARM}
          ${CMAKE_BINARY_DIR}/mcu/ugv_lockstep_mps2.elf ${CMAKE_BINARY_DIR}/tests/mcu/lockstep)
add_test(NAME Mcu.LockstepComparisonFindsDifferences
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_lockstep.py --self-test)
set_tests_properties(Mcu.LockstepHostAndEmulatedBoardAgree Mcu.LockstepComparisonFindsDifferences
  PROPERTIES LABELS mcu TIMEOUT 300)
