# Thin executables: argument parsing and wiring only.
# Every apps/ugv/cmd_*.cpp registers one `ugv` subcommand (see command.h).
file(GLOB ugv_cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/ugv/*.cpp)
add_executable(ugv ${ugv_cli_sources})
target_link_libraries(ugv PRIVATE ugv_core CLI11::CLI11 ugv_warnings)
# montecarlo and tune under mpirun (apps/ugv/mpi_campaign.h); the core knows nothing of MPI.
target_link_libraries(ugv PRIVATE MPI::MPI_CXX)
# One version for every program: the project's (answer to --version).
target_compile_definitions(ugv PRIVATE UGV_VERSION="${PROJECT_VERSION}")
foreach(layer io client teleop firmware companion rosbag)
  if(TARGET ugv_${layer})
    target_link_libraries(ugv PRIVATE ugv_${layer})
  endif()
endforeach()

foreach(app firmware companion)
  file(GLOB app_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/ugv-${app}/*.cpp)
  if(app_sources)
    add_executable(ugv-${app} ${app_sources})
    target_link_libraries(ugv-${app} PRIVATE ugv_${app} CLI11::CLI11 ugv_warnings)
    # The command-line contract shared by the two programs (common/program_cli.h).
    target_include_directories(ugv-${app} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/common)
    target_compile_definitions(ugv-${app} PRIVATE UGV_VERSION="${PROJECT_VERSION}")
  endif()
endforeach()

# The host side of the lockstep check of the firmware core (docs/firmware.md, "Lockstep check").
add_executable(ugv-lockstep ${CMAKE_CURRENT_SOURCE_DIR}/ugv-lockstep/main.cpp)
target_link_libraries(ugv-lockstep PRIVATE ugv_firmware CLI11::CLI11 ugv_warnings)
target_include_directories(ugv-lockstep PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/common)
target_compile_definitions(ugv-lockstep PRIVATE UGV_VERSION="${PROJECT_VERSION}")
