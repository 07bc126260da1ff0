# libFuzzer targets for the readers of untrusted bytes (-DUGV_BUILD_FUZZ=ON,
# clang only). scripts/run-fuzz.sh builds them and runs each briefly on the
# committed corpus (fuzz/corpus/<name>/) plus what fuzz_make_corpus generates.
#
# A fuzzer only sees the code that is instrumented for coverage, so in a tree
# configured with UGV_BUILD_FUZZ the libraries under test (ugv_core,
# ugv_firmware, ugv_teleop) are compiled with -fsanitize=fuzzer-no-link plus ASan
# and UBSan, and everything linking them links the sanitizer runtimes. Use a build tree of
# its own for fuzzing (scripts/run-fuzz.sh uses build-fuzz/).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "UGV_BUILD_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
endif()

set(UGV_FUZZ_SANITIZERS -fsanitize=address,undefined -fno-sanitize-recover=undefined
                        -fno-omit-frame-pointer)
set(UGV_FUZZ_LIBS ugv_core ugv_firmware ugv_teleop)
if(TARGET ugv_rosbag)
  list(APPEND UGV_FUZZ_LIBS ugv_rosbag ugv_rosbag_reader)
endif()
foreach(lib IN LISTS UGV_FUZZ_LIBS)
  target_compile_options(${lib} PRIVATE -fsanitize=fuzzer-no-link ${UGV_FUZZ_SANITIZERS})
  target_link_options(${lib} INTERFACE -fsanitize=address,undefined)
endforeach()

# name -> target fuzz_<name>, corpus fuzz/corpus/<name>/
set(UGV_FUZZ_TARGETS
  mavlink_parser     # parser + decoders + re-encode
  mavlink_signature  # signature / replay check under require-signing
  mavlink_receive    # datagrams -> Link::Receive -> firmware command handling, FSM, telemetry
  mission            # mission YAML reader
  manifest           # dataset manifest + its CSV experiments + preprocessing
  model_file         # model file (JSON) reader of every family + its plant / run
  mat                # .mat reader (matio)
  map_image          # occupancy-map images (PGM, PNG) + map YAML, inflation, planner
  gamepad            # gamepad recordings (evemu format) + mapping YAML
  csv)               # CSV table reader
# The bag import exists when ROS's bag library is installed (src/ugv/rosbag).
if(TARGET ugv_rosbag)
  list(APPEND UGV_FUZZ_TARGETS bag)  # ROS 1 bag import: records, bounded message decoding
endif()
foreach(name IN LISTS UGV_FUZZ_TARGETS)
  add_executable(fuzz_${name} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_${name}.cpp)
  target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer ${UGV_FUZZ_SANITIZERS})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer ${UGV_FUZZ_SANITIZERS})
  target_link_libraries(fuzz_${name} PRIVATE ugv_core ugv_warnings)
endforeach()
# The receive target drives the firmware's private receive and step functions
# single-threaded (no access to them otherwise without changing the firmware).
target_compile_options(fuzz_mavlink_receive PRIVATE -fno-access-control)
target_link_libraries(fuzz_mavlink_receive PRIVATE ugv_firmware)
target_link_libraries(fuzz_mat PRIVATE PkgConfig::MATIO)
target_link_libraries(fuzz_gamepad PRIVATE ugv_teleop)
if(TARGET fuzz_bag)
  target_link_libraries(fuzz_bag PRIVATE ugv_rosbag)
endif()

# Seed generator: writes fuzz/corpus/<name>/ from the project's own encoders
# (MAVLink Link::Pack, MissionToYaml, WriteManifest, SaveModel, matio).
add_executable(fuzz_make_corpus ${CMAKE_CURRENT_SOURCE_DIR}/make_corpus.cpp)
target_compile_options(fuzz_make_corpus PRIVATE ${UGV_FUZZ_SANITIZERS})
target_link_options(fuzz_make_corpus PRIVATE ${UGV_FUZZ_SANITIZERS})
target_link_libraries(fuzz_make_corpus PRIVATE ugv_core ugv_warnings PkgConfig::MATIO)
