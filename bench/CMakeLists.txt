# Benchmarks (not tests): Google Benchmark programs and the scripts that run them against peers.
find_package(benchmark REQUIRED)
get_filename_component(XYOLO_SHARED_DATA ${PROJECT_SOURCE_DIR}/../shared/data ABSOLUTE)

add_executable(bench_dataset bench_dataset.cpp)
target_link_libraries(bench_dataset PRIVATE xyolo_dataset benchmark::benchmark)
target_compile_definitions(bench_dataset PRIVATE XYOLO_SHARED_DATA="${XYOLO_SHARED_DATA}")

if(TARGET OpenCV::dnn)
  add_executable(bench_runtime bench_runtime.cpp)
  target_link_libraries(bench_runtime PRIVATE xyolo_infer xyolo_dataset OpenCV::dnn ${CMAKE_DL_LIBS})
endif()

# oneDNN (libdnnl-dev): Debian's dnnl-config.cmake insists on OpenCL, so the library is found directly.
find_library(DNNL_LIBRARY dnnl)
find_path(DNNL_INCLUDE_DIR dnnl.hpp)
if(DNNL_LIBRARY AND DNNL_INCLUDE_DIR)
  add_executable(bench_onednn bench_onednn.cpp)
  target_include_directories(bench_onednn PRIVATE ${DNNL_INCLUDE_DIR})
  target_link_libraries(bench_onednn PRIVATE xyolo_infer ${DNNL_LIBRARY})
endif()

add_executable(bench_loader bench_loader.cpp)
target_link_libraries(bench_loader PRIVATE xyolo_dataset xyolo_train)

add_executable(bench_train bench_train.cpp)
target_link_libraries(bench_train PRIVATE xyolo_train)

# The decoding's worst case, random weights (tests/support's randomize).
if(TARGET xyolo_infer_test_support)
  add_executable(bench_decode bench_decode.cpp)
  target_link_libraries(bench_decode PRIVATE xyolo_infer_test_support)
endif()

add_executable(bench_fresh_memory bench_fresh_memory.cpp)
