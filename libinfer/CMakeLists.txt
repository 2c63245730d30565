# libinfer: the embedded runtime. Nothing but the C++ standard library, so it builds alone on a
# robot:  cmake -S libinfer -B build-pi && cmake --build build-pi
cmake_minimum_required(VERSION 3.18)
if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  project(xyolo_infer LANGUAGES CXX)
  set(CMAKE_CXX_STANDARD 17)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
  if(NOT CMAKE_BUILD_TYPE)
    set(CMAKE_BUILD_TYPE Release)
  endif()
endif()

add_library(xyolo_infer STATIC
  error.cpp
  cfg.cpp
  weights.cpp
  kernels.cpp
  direct_conv.cpp
  layers.cpp
  network.cpp
  detector.cpp
  evaluate.cpp
)
target_include_directories(xyolo_infer PUBLIC include)
target_compile_options(xyolo_infer PRIVATE -Wall -Wextra)
# NMS's vectorised IoU must round as iou() does (no fused multiply-adds in one of them).
set_source_files_properties(detector.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
# logistic_in_place's clamp vectorises only where a comparison may not trap (we never read the
# floating-point exception flags): under the default -ftrapping-math, GCC kept that loop scalar.
set_source_files_properties(kernels.cpp PROPERTIES COMPILE_OPTIONS -fno-trapping-math)
set_target_properties(xyolo_infer PROPERTIES POSITION_INDEPENDENT_CODE ON)

# The robot-side example, built with the library alone.
add_executable(xyolo_detect_example ${CMAKE_CURRENT_SOURCE_DIR}/../examples/detect_example.cpp)
target_link_libraries(xyolo_detect_example PRIVATE xyolo_infer)

# libinfer-only self-test and bench, for the robot's CPU (CI runs them under qemu-user).
add_executable(xyolo_infer_selftest tools/infer_selftest.cpp)
target_link_libraries(xyolo_infer_selftest PRIVATE xyolo_infer)
add_executable(xyolo_infer_bench tools/infer_bench.cpp)
target_link_libraries(xyolo_infer_bench PRIVATE xyolo_infer)
# Random frames through Detector::detect(Frame); scripts/asan_frames.sh runs it under ASan + UBSan.
add_executable(xyolo_frame_torture tools/frame_torture.cpp)
target_link_libraries(xyolo_frame_torture PRIVATE xyolo_infer)

# ONNX export (xyolo export --format onnx): only where Debian's libonnx-dev and libprotobuf-dev are
# found, so that the runtime above still builds with nothing but a compiler.
# Never for a cross build: the host's libraries would not link for the robot.
if(NOT CMAKE_CROSSCOMPILING)
  find_package(Protobuf QUIET)
  if(Protobuf_FOUND)
    find_package(ONNX QUIET)
  endif()
endif()
if(ONNX_FOUND)
  add_library(xyolo_onnx STATIC onnx/onnx_export.cpp)
  target_link_libraries(xyolo_onnx PUBLIC xyolo_infer PRIVATE onnx onnx_proto protobuf::libprotobuf)
  target_compile_options(xyolo_onnx PRIVATE -Wall -Wextra)
else()
  message(STATUS "libonnx-dev or libprotobuf-dev absent: xyolo_onnx (ONNX export) is not built")
endif()
