cmake_minimum_required(VERSION 3.18)
project(xyolo VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(XYOLO_BUILD_TESTS "Build the GoogleTest suite" ON)
option(XYOLO_BUILD_BENCH "Build the benchmarks (Google Benchmark)" ON)
option(XYOLO_FUZZ "Build the libFuzzer targets of tests/fuzz (clang; bench/fuzz.sh sets it)" OFF)

add_subdirectory(libinfer)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
find_package(Threads REQUIRED)
find_package(OpenCVModules REQUIRED)  # cmake/FindOpenCVModules.cmake: core, imgproc, imgcodecs
find_package(nlohmann_json 3 REQUIRED)
find_package(valijson REQUIRED)
find_package(CLI11 REQUIRED)

add_subdirectory(schemas)
add_subdirectory(libdataset)
add_subdirectory(libtrain)
add_subdirectory(apps)

if(XYOLO_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(XYOLO_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(XYOLO_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
