# libFuzzer targets for the parsers of untrusted bytes (-DUGV_BUILD_FUZZ=ON,
# clang only). scripts/run-fuzz.sh builds and runs them briefly on fuzz/corpus.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "UGV_BUILD_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
endif()
foreach(target parser signature)
  add_executable(fuzz_mavlink_${target} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_mavlink_${target}.cpp)
  target_compile_options(fuzz_mavlink_${target} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(fuzz_mavlink_${target} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(fuzz_mavlink_${target} PRIVATE ugv_core ugv_warnings)
endforeach()
