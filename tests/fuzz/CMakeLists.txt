# libFuzzer targets, one per parser (bench/fuzz.sh configures a clang build with
# -DXYOLO_FUZZ=ON, builds these and runs them). The whole build carries ASan, UBSan and the
# fuzzer's coverage instrumentation; only these targets link libFuzzer's main.
add_library(xyolo_fuzz_support STATIC fuzz_support.cpp)

function(xyolo_fuzz_target name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE xyolo_fuzz_support)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()

xyolo_fuzz_target(fuzz_imagetagger_lines fuzz_exports.cpp)
target_link_libraries(fuzz_imagetagger_lines PRIVATE xyolo_dataset)
xyolo_fuzz_target(fuzz_imagetagger_yaml fuzz_exports.cpp)
target_link_libraries(fuzz_imagetagger_yaml PRIVATE xyolo_dataset)
target_compile_definitions(fuzz_imagetagger_yaml PRIVATE XYOLO_FUZZ_YAML)
xyolo_fuzz_target(fuzz_darknet_dataset fuzz_darknet_dataset.cpp)
target_link_libraries(fuzz_darknet_dataset PRIVATE xyolo_dataset OpenCV::core_imgproc_imgcodecs)
xyolo_fuzz_target(fuzz_cfg fuzz_cfg.cpp)
target_link_libraries(fuzz_cfg PRIVATE xyolo_infer)
xyolo_fuzz_target(fuzz_weights fuzz_weights.cpp)
target_link_libraries(fuzz_weights PRIVATE xyolo_infer)
xyolo_fuzz_target(fuzz_loss_log fuzz_loss_log.cpp)
target_link_libraries(fuzz_loss_log PRIVATE xyolo_train)
xyolo_fuzz_target(fuzz_augment_config fuzz_augment_config.cpp)
target_link_libraries(fuzz_augment_config PRIVATE xyolo_dataset)
xyolo_fuzz_target(fuzz_scene_config fuzz_scene_config.cpp)
target_link_libraries(fuzz_scene_config PRIVATE xyolo_dataset)
xyolo_fuzz_target(fuzz_sweep_space fuzz_sweep_space.cpp)
target_link_libraries(fuzz_sweep_space PRIVATE xyolo_train)
# The manifest reader lives in the command (apps/model_files.cpp); its source is built in here.
xyolo_fuzz_target(fuzz_model_manifest fuzz_model_manifest.cpp
  ${PROJECT_SOURCE_DIR}/apps/model_files.cpp)
target_include_directories(fuzz_model_manifest PRIVATE ${PROJECT_SOURCE_DIR}/apps)
target_link_libraries(fuzz_model_manifest PRIVATE xyolo_dataset xyolo_infer CLI11::CLI11)
target_compile_definitions(fuzz_model_manifest PRIVATE
  XYOLO_MODELS_DIR="${PROJECT_SOURCE_DIR}/examples/models")
