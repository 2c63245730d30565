find_package(GTest REQUIRED)
include(GoogleTest)

# Tests read the real data of ../shared/data in place and skip with a message when it is absent.
get_filename_component(XYOLO_SHARED_DATA ${PROJECT_SOURCE_DIR}/../shared/data ABSOLUTE)

# xyolo_test(NAME [SERIAL] SOURCES...): SERIAL tests run alone (they time themselves).
function(xyolo_test name)
  cmake_parse_arguments(PARSE_ARGV 1 arg "SERIAL" "" "")
  add_executable(${name} ${arg_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE GTest::gtest_main xyolo_test_support)
  if(arg_SERIAL)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES RUN_SERIAL TRUE)
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
  endif()
endfunction()

add_library(xyolo_test_support STATIC support/test_support.cpp)
target_include_directories(xyolo_test_support PUBLIC support)
target_link_libraries(xyolo_test_support PUBLIC GTest::gtest xyolo_dataset)
target_compile_definitions(xyolo_test_support PUBLIC
  XYOLO_SHARED_DATA="${XYOLO_SHARED_DATA}"
  XYOLO_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  XYOLO_BINARY="$<TARGET_FILE:xyolo>")

add_library(xyolo_infer_test_support STATIC support/infer_support.cpp)
target_link_libraries(xyolo_infer_test_support PUBLIC xyolo_infer xyolo_test_support)

xyolo_test(test_dataset
  libdataset/test_imagetagger_lines.cpp
  libdataset/test_imagetagger_yaml.cpp
  libdataset/test_labels.cpp
  libdataset/test_darknet_reader.cpp
  libdataset/test_split.cpp
  libdataset/test_image_file.cpp
  libdataset/test_synth.cpp
  libdataset/test_schemas.cpp
  libdataset/test_augment.cpp
  libdataset/test_loader.cpp
  libdataset/test_mesh_raster.cpp
  libdataset/test_scene.cpp
  libdataset/test_real_frames.cpp
)
# assimp directly too: a mesh test exports an FBX with it (mesh.cpp reads it back).
find_package(assimp REQUIRED)
target_link_libraries(test_dataset PRIVATE xyolo_dataset assimp::assimp)

xyolo_test(test_golden_darknet_hsv libdataset/test_golden_darknet_hsv.cpp)
target_link_libraries(test_golden_darknet_hsv PRIVATE xyolo_dataset ${CMAKE_DL_LIBS})

xyolo_test(test_apps
  apps/test_convert.cpp
  apps/test_darknet_compat.cpp
  apps/test_main_job.cpp
  apps/test_torso_labels.cpp
  apps/test_runtime_commands.cpp
  apps/test_loss_check.cpp
  apps/test_train_command.cpp
  apps/test_retrain.cpp
  apps/test_sweep.cpp
)
target_link_libraries(test_apps PRIVATE xyolo_dataset xyolo_infer_test_support)
target_compile_definitions(test_apps PRIVATE XYOLO_EXAMPLE_BINARY="$<TARGET_FILE:xyolo_detect_example>")
add_dependencies(test_apps xyolo_detect_example)
add_dependencies(test_apps xyolo)

# The runtime's tests. Golden tests link Debian's libdarknet.so (the `darknet` package) when present.

xyolo_test(test_infer
  libinfer/test_cfg.cpp
  libinfer/test_detector.cpp
  libinfer/test_evaluate.cpp
  libinfer/test_kernels.cpp
  libinfer/test_layers.cpp
)
target_link_libraries(test_infer PRIVATE xyolo_infer_test_support)
# The kernels' AVX2 path as well, on a machine that would choose AVX-512 (XYOLO_KERNEL narrows the
# choice; where AVX2 is absent too, the reference runs and the tests skip).
add_test(NAME Kernels.Avx2Path COMMAND test_infer --gtest_filter=Kernels.*)
set_tests_properties(Kernels.Avx2Path PROPERTIES ENVIRONMENT XYOLO_KERNEL=avx2)

xyolo_test(test_golden_darknet libinfer/test_golden_darknet.cpp)
target_link_libraries(test_golden_darknet PRIVATE xyolo_infer_test_support ${CMAKE_DL_LIBS})
add_dependencies(test_golden_darknet xyolo)  # trains the weights it checks
find_path(DARKNET_INCLUDE_DIR darknet.h PATHS /usr/lib/darknet/include NO_DEFAULT_PATH)
if(DARKNET_INCLUDE_DIR)
  target_include_directories(test_golden_darknet_hsv PRIVATE ${DARKNET_INCLUDE_DIR})
  target_compile_definitions(test_golden_darknet_hsv PRIVATE XYOLO_HAVE_DARKNET_H)
  target_include_directories(test_golden_darknet PRIVATE ${DARKNET_INCLUDE_DIR})
  target_compile_definitions(test_golden_darknet PRIVATE XYOLO_HAVE_DARKNET_H)
endif()

if(TARGET OpenCV::dnn)
  xyolo_test(test_golden_opencv libinfer/test_golden_opencv.cpp)
  target_link_libraries(test_golden_opencv PRIVATE xyolo_infer_test_support OpenCV::dnn)
  add_dependencies(test_golden_opencv xyolo)
else()
  message(WARNING "OpenCV's dnn module (libopencv-dnn-dev) is absent: the OpenCV golden test is not built")
endif()

# libinfer alone, cross-compiled for the Raspberry Pi and run under qemu-user (skipped without them).
foreach(arch aarch64 armhf)
  add_test(NAME libinfer_cross_${arch}
           COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/cross_test.sh ${arch} ${CMAKE_BINARY_DIR}/cross-${arch}
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(libinfer_cross_${arch} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900)
endforeach()

# The runtime's detect(Frame) on 100,000 random frames, libinfer built under ASan and UBSan.
add_test(NAME libinfer_asan_random_frames
         COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/asan_frames.sh ${CMAKE_BINARY_DIR}/asan-infer 100000
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(libinfer_asan_random_frames PROPERTIES TIMEOUT 900)

# SERIAL: the budget test measures its own speed, other tests beside it would move the plan.
xyolo_test(test_train SERIAL libtrain/test_gradients.cpp libtrain/test_yolo_loss.cpp libtrain/test_optimizer_xnor.cpp
  libtrain/test_loss_curve.cpp libtrain/test_schedule_cfg.cpp libtrain/test_trainer.cpp
  libtrain/test_fast_kernels.cpp libtrain/test_report.cpp libtrain/test_sweep.cpp
  libtrain/test_multi_scale.cpp)
target_link_libraries(test_train PRIVATE xyolo_train xyolo_infer_test_support)
add_dependencies(test_train xyolo)


xyolo_test(test_golden_darknet_train libtrain/test_golden_darknet_train.cpp)
target_link_libraries(test_golden_darknet_train PRIVATE xyolo_train xyolo_infer_test_support ${CMAKE_DL_LIBS})
if(DARKNET_INCLUDE_DIR)
  target_include_directories(test_golden_darknet_train PRIVATE ${DARKNET_INCLUDE_DIR})
  target_compile_definitions(test_golden_darknet_train PRIVATE XYOLO_HAVE_DARKNET_H)
endif()

# ONNX export against OpenCV DNN's ONNX importer (and python3-onnx's checker where present).
if(TARGET xyolo_onnx AND TARGET OpenCV::dnn)
  xyolo_test(test_onnx_export libinfer/test_onnx_export.cpp)
  target_link_libraries(test_onnx_export PRIVATE xyolo_onnx xyolo_infer_test_support OpenCV::dnn OpenCV::core_imgproc_imgcodecs)
  add_dependencies(test_onnx_export xyolo)
  # The README's OpenCV example, built and run by the test on the exported file.
  add_executable(xyolo_onnx_opencv_example ${PROJECT_SOURCE_DIR}/examples/onnx_opencv_example.cpp)
  target_link_libraries(xyolo_onnx_opencv_example PRIVATE OpenCV::dnn OpenCV::core_imgproc_imgcodecs)
  add_dependencies(test_onnx_export xyolo_onnx_opencv_example)
  target_compile_definitions(test_onnx_export PRIVATE XYOLO_ONNX_EXAMPLE="$<TARGET_FILE:xyolo_onnx_opencv_example>")
endif()

# Issue 19's reliability runs, each a script that builds or draws what it needs:
# every parser fuzzed for 15 s under ASan and UBSan (bench/fuzz.sh runs longer), kill -9 at random
# moments of convert, augment and train (bench/kill-loop.sh, 50 kills there, 5 here), and a full
# disk (a tmpfs; skipped where mounting is not allowed).
add_test(NAME fuzz_parsers
         COMMAND bash ${PROJECT_SOURCE_DIR}/bench/fuzz.sh --seconds 15 --seed 1 --build ${CMAKE_BINARY_DIR}/fuzz
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
add_test(NAME kill_loop
         COMMAND bash ${PROJECT_SOURCE_DIR}/bench/kill-loop.sh --kills 5 --work ${CMAKE_BINARY_DIR}/kill-loop
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(kill_loop PROPERTIES ENVIRONMENT "XYOLO=$<TARGET_FILE:xyolo>")
add_test(NAME full_disk
         COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/full_disk_test.sh $<TARGET_FILE:xyolo>
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(fuzz_parsers kill_loop full_disk PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 1500)
