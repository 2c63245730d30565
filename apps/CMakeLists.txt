# The xyolo command: git-style subcommands, one file each, thin over the libraries.
add_executable(xyolo
  main.cpp
  dataset_options.cpp
  synth.cpp
  retrain.cpp
  validate.cpp
  convert.cpp
  show.cpp
  stats.cpp
  model_files.cpp
  info.cpp
  detect.cpp
  eval.cpp
  bench.cpp
  augment.cpp
  loss_check.cpp
  train_options.cpp
  train.cpp
  anchors.cpp
  export.cpp
  sweep.cpp
)
target_link_libraries(xyolo PRIVATE xyolo_dataset xyolo_infer xyolo_train CLI11::CLI11 OpenCV::core_imgproc_imgcodecs)
target_compile_options(xyolo PRIVATE -Wall -Wextra)
target_compile_definitions(xyolo PRIVATE XYOLO_VERSION="${PROJECT_VERSION}"
  XYOLO_MODELS_DIR="${PROJECT_SOURCE_DIR}/examples/models")
if(TARGET xyolo_onnx)
  target_link_libraries(xyolo PRIVATE xyolo_onnx)
  target_compile_definitions(xyolo PRIVATE XYOLO_HAVE_ONNX)
endif()
