# libtrain: the training engine. Depends on libinfer (layers, shapes) and libdataset (loader).
add_library(xyolo_train STATIC
  kernels.cpp
  fast_conv.cpp
  fast_norm.cpp
  onednn_conv.cpp
  schedule.cpp
  init.cpp
  checkpoint.cpp
  training_data.cpp
  charts.cpp
  trainer.cpp
  model_folder.cpp
  run_lock.cpp
  yolo_loss.cpp
  xnor.cpp
  optimizer.cpp
  engine.cpp
  multi_scale.cpp
  loss_curve.cpp
  verdict_document.cpp
  augment_from_cfg.cpp
  family.cpp
  scoring.cpp
  report.cpp
  durations.cpp
  html.cpp
  sweep.cpp
  sweep_runner.cpp
  sweep_report.cpp
)
find_package(OpenSSL REQUIRED)  # base64 of the report's inline pictures (EVP_EncodeBlock)
find_package(Ceres REQUIRED)  # learning-curve fits of the early-abort check
target_include_directories(xyolo_train PUBLIC include)
find_package(OpenMP REQUIRED)  # the training kernels' parallel loops
# oneDNN (libdnnl-dev): Debian's dnnl-config.cmake insists on OpenCL, so the library is found directly.
find_library(DNNL_LIBRARY dnnl REQUIRED)
find_path(DNNL_INCLUDE_DIR dnnl.h REQUIRED)
target_include_directories(xyolo_train PRIVATE ${DNNL_INCLUDE_DIR})
target_link_libraries(xyolo_train PUBLIC xyolo_infer xyolo_dataset OpenMP::OpenMP_CXX
  PRIVATE Ceres::ceres ${DNNL_LIBRARY} OpenSSL::Crypto)
target_compile_options(xyolo_train PRIVATE -Wall -Wextra)

# examples/xyolo.cfg built in: `xyolo init-cfg` and `xyolo train` without --cfg start from it;
# examples/augment-light.yaml too: the default recipe's augmentation (`--augment light`).
file(READ ${PROJECT_SOURCE_DIR}/examples/xyolo.cfg XYOLO_EXAMPLE_CFG)
file(READ ${PROJECT_SOURCE_DIR}/examples/augment-light.yaml XYOLO_LIGHT_AUGMENT)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/examples/xyolo.cfg
  ${PROJECT_SOURCE_DIR}/examples/augment-light.yaml)
file(GENERATE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/example_cfg.cpp CONTENT
  "// Generated from examples/xyolo.cfg and examples/augment-light.yaml by libtrain/CMakeLists.txt. Do not edit.\nnamespace xyolo::train {\nextern const char* const kXyoloExampleCfg;\nconst char* const kXyoloExampleCfg = R\"xyolo_cfg(${XYOLO_EXAMPLE_CFG})xyolo_cfg\";\nextern const char* const kLightAugmentYaml;\nconst char* const kLightAugmentYaml = R\"xyolo_yaml(${XYOLO_LIGHT_AUGMENT})xyolo_yaml\";\n}\n")
target_sources(xyolo_train PRIVATE xyolo_cfg.cpp ${CMAKE_CURRENT_BINARY_DIR}/example_cfg.cpp)
