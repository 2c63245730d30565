# libtrain: the training engine. Depends on libinfer (layers, shapes) and libdataset (loader).
add_library(xyolo_train STATIC
  kernels.cpp
  yolo_loss.cpp
  xnor.cpp
  optimizer.cpp
  engine.cpp
  loss_curve.cpp
  augment_from_cfg.cpp
)
find_package(Ceres REQUIRED)  # learning-curve fits of the early-abort check
target_include_directories(xyolo_train PUBLIC include)
target_link_libraries(xyolo_train PUBLIC xyolo_infer xyolo_dataset PRIVATE Ceres::ceres)
target_compile_options(xyolo_train PRIVATE -Wall -Wextra)
