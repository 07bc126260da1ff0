file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(ugv_bench ${bench_sources})
target_link_libraries(ugv_bench PRIVATE ugv_core benchmark::benchmark benchmark::benchmark_main ugv_warnings)
foreach(layer firmware companion)
  if(TARGET ugv_${layer})
    target_link_libraries(ugv_bench PRIVATE ugv_${layer})
  endif()
endforeach()

# The MAVLink benchmarks alone (they need only the core library), so the codec
# can be measured without building the firmware and companion layers.
add_executable(bench_mavlink ${CMAKE_CURRENT_SOURCE_DIR}/bench_mavlink.cpp)
target_link_libraries(bench_mavlink PRIVATE
  ugv_core benchmark::benchmark benchmark::benchmark_main ugv_warnings)

# The guidance, control and closed-loop benchmarks alone (core library only).
add_executable(bench_gnc ${CMAKE_CURRENT_SOURCE_DIR}/bench_gnc.cpp)
target_link_libraries(bench_gnc PRIVATE
  ugv_core benchmark::benchmark benchmark::benchmark_main ugv_warnings)
# The grey-box benchmarks alone (core library only).
add_executable(bench_greybox ${CMAKE_CURRENT_SOURCE_DIR}/bench_greybox.cpp)
target_link_libraries(bench_greybox PRIVATE
  ugv_core benchmark::benchmark benchmark::benchmark_main ugv_warnings)

# OMPL's sampling planners against the grid planner (docs/navigation.md, "Choosing the
# planner"): a measurement program, built only when OMPL (libompl-dev) is installed.
find_package(ompl QUIET)
if(OMPL_FOUND)
  add_executable(planner_comparison ${CMAKE_CURRENT_SOURCE_DIR}/ompl/planner_comparison.cpp)
  target_include_directories(planner_comparison SYSTEM PRIVATE ${OMPL_INCLUDE_DIRS})
  target_link_libraries(planner_comparison PRIVATE ugv_core ${OMPL_LIBRARIES} ugv_warnings)
endif()
