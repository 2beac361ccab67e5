# Imported targets OpenCV::core, OpenCV::imgproc, OpenCV::imgcodecs from Debian's split OpenCV -dev
# packages (libopencv-{core,imgproc,imgcodecs}-dev), which install headers and libraries but no
# OpenCVConfig.cmake. We need only these three modules; the full libopencv-dev pulls in hundreds of MB.
find_path(OpenCV_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
foreach(module core imgproc imgcodecs)
  find_library(OpenCV_${module}_LIBRARY NAMES opencv_${module} REQUIRED)
  add_library(OpenCV::${module} UNKNOWN IMPORTED)
  set_target_properties(OpenCV::${module} PROPERTIES IMPORTED_LOCATION ${OpenCV_${module}_LIBRARY}
                        INTERFACE_INCLUDE_DIRECTORIES ${OpenCV_INCLUDE_DIR})
endforeach()
message(STATUS "OpenCV modules: ${OpenCV_INCLUDE_DIR}")
