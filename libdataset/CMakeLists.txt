# libdataset: annotation formats, labels, validation, splits, synthetic scenes.
find_package(OpenSSL REQUIRED)  # SHA-256 of the source exports, recorded in dataset.json

add_library(xyolo_dataset STATIC
  error.cpp
  text_util.cpp
  image_file.cpp
  schema.cpp
  export_reader.cpp
  imagetagger_lines.cpp
  imagetagger_yaml.cpp
  darknet_reader.cpp
  report.cpp
  labels.cpp
  split.cpp
  progress.cpp
  dataset.cpp
  darknet_writer.cpp
  synth.cpp
  draw.cpp
  stats.cpp
)
target_include_directories(xyolo_dataset PUBLIC include)
target_link_libraries(xyolo_dataset
  PUBLIC nlohmann_json::nlohmann_json OpenCV::core_imgproc_imgcodecs Threads::Threads
  PRIVATE xyolo_schemas valijson yaml-cpp OpenSSL::Crypto)
target_compile_options(xyolo_dataset PRIVATE -Wall -Wextra)
