cmake_minimum_required(VERSION 3.25)
project(ugv VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(UGV_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(UGV_BUILD_BENCH "Build the Google Benchmark binary ugv_bench" ON)
option(UGV_BUILD_FUZZ "Build libFuzzer targets (needs clang)" OFF)
# The Python module `ugv` (pybind11, docs/python.md); never in the sanitizer build, whose
# instrumented library a plain Python interpreter cannot load.
option(UGV_BUILD_PYTHON "Build the Python module ugv (pybind11)" ON)

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

include(cmake/warnings.cmake)
include(cmake/sanitizers.cmake)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Ceres REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(fmt REQUIRED)
find_package(CLI11 REQUIRED)
find_package(OpenSSL REQUIRED)
find_package(Threads REQUIRED)
# ugv tune: CMA-ES (libpagmo-dev). Linked statically: the shared library registers
# every pagmo type when it is loaded, ~60 ms more start-up for each program.
find_package(pagmo REQUIRED)
find_package(TBB REQUIRED)
find_library(UGV_PAGMO_STATIC NAMES libpagmo.a REQUIRED)
add_library(ugv_pagmo INTERFACE)
target_include_directories(ugv_pagmo SYSTEM INTERFACE
  $<TARGET_PROPERTY:Pagmo::pagmo,INTERFACE_INCLUDE_DIRECTORIES>)
target_link_libraries(ugv_pagmo INTERFACE ${UGV_PAGMO_STATIC}
  $<TARGET_PROPERTY:Pagmo::pagmo,INTERFACE_LINK_LIBRARIES> TBB::tbb)
find_package(PkgConfig REQUIRED)
# montecarlo and tune under mpirun (OpenMPI: libopenmpi-dev, openmpi-bin); the ugv program only.
find_package(MPI REQUIRED COMPONENTS CXX)
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET matio)
find_package(ZLIB REQUIRED)  # the .mat reader inflates compressed elements to check them
find_package(PNG REQUIRED)  # occupancy maps in PNG (navigation/map_file.h)

# The source tree of the project, used by tests and apps to find bundled data.
set(UGV_SOURCE_DIR ${CMAKE_SOURCE_DIR})

add_subdirectory(src/ugv)
add_subdirectory(apps)

include(CTest)
if(BUILD_TESTING)
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
# After CTest: the module's pytest suite is a ctest test (label python).
if(UGV_BUILD_PYTHON AND NOT UGV_SANITIZE)
  add_subdirectory(python)
endif()
if(UGV_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
if(UGV_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()
