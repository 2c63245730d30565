# Finds the OpenCV 4 modules xyolo uses. Debian ships OpenCVConfig.cmake only in libopencv-dev, which
# drags in VTK and Qt; the per-module -dev packages have the headers and libraries, found here.
# Defines the imported target OpenCV::core_imgproc_imgcodecs and, if present, OpenCV::dnn.
find_path(OpenCV_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4)
foreach(module core imgproc imgcodecs)
  find_library(OpenCV_${module}_LIBRARY opencv_${module})
endforeach()
find_library(OpenCV_dnn_LIBRARY opencv_dnn)

include(FindPackageHandleStandardArgs)
find_package_handle_standard_args(OpenCVModules REQUIRED_VARS OpenCV_INCLUDE_DIR
  OpenCV_core_LIBRARY OpenCV_imgproc_LIBRARY OpenCV_imgcodecs_LIBRARY)

if(OpenCVModules_FOUND AND NOT TARGET OpenCV::core_imgproc_imgcodecs)
  add_library(OpenCV::core_imgproc_imgcodecs INTERFACE IMPORTED)
  set_target_properties(OpenCV::core_imgproc_imgcodecs PROPERTIES
    INTERFACE_INCLUDE_DIRECTORIES "${OpenCV_INCLUDE_DIR}"
    INTERFACE_LINK_LIBRARIES
      "${OpenCV_imgcodecs_LIBRARY};${OpenCV_imgproc_LIBRARY};${OpenCV_core_LIBRARY}")
  if(OpenCV_dnn_LIBRARY)
    add_library(OpenCV::dnn INTERFACE IMPORTED)
    set_target_properties(OpenCV::dnn PROPERTIES
      INTERFACE_INCLUDE_DIRECTORIES "${OpenCV_INCLUDE_DIR}"
      INTERFACE_LINK_LIBRARIES "${OpenCV_dnn_LIBRARY};OpenCV::core_imgproc_imgcodecs")
  endif()
endif()
