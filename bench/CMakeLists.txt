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
