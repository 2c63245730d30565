# libdataset: annotation formats, labels, validation, splits, synthetic scenes.
find_package(OpenSSL REQUIRED)  # SHA-256 of the source exports, recorded in dataset.json
# libyaml: its event parser is 10x faster than yaml-cpp's node builder on ImageTagger exports.
find_path(LIBYAML_INCLUDE_DIR yaml.h REQUIRED)
find_library(LIBYAML_LIBRARY yaml REQUIRED)

add_library(xyolo_dataset STATIC
  error.cpp
  text_util.cpp
  image_file.cpp
  schema.cpp
  export_reader.cpp
  imagetagger_lines.cpp
  imagetagger_yaml.cpp
  yaml_tree.cpp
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
  augment.cpp
  colour_pass.cpp
  loader.cpp
  darknet_dataset.cpp
  anchors.cpp
  mesh.cpp
  raster.cpp
  shapes.cpp
  scene.cpp
  real_frames.cpp
)
target_include_directories(xyolo_dataset PUBLIC include)
find_package(assimp REQUIRED)  # 3-D meshes for synthetic scenes (mesh.cpp)
target_link_libraries(xyolo_dataset
  PUBLIC nlohmann_json::nlohmann_json OpenCV::core_imgproc_imgcodecs Threads::Threads
  PRIVATE xyolo_schemas valijson ${LIBYAML_LIBRARY} OpenSSL::Crypto assimp::assimp)
target_include_directories(xyolo_dataset PRIVATE ${LIBYAML_INCLUDE_DIR})
target_compile_options(xyolo_dataset PRIVATE -Wall -Wextra)
# The colour pass's loops select between computed values; GCC if-converts them (and so vectorises
# them) only when floating-point operations may be speculated. Results are the same IEEE values.
set_source_files_properties(colour_pass.cpp PROPERTIES COMPILE_OPTIONS -fno-trapping-math)
