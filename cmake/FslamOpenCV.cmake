# OpenCV core, imgproc, imgcodecs, videoio, video (DIS optical flow) as the target fslam::opencv.
# Uses OpenCVConfig.cmake when present; otherwise the per-component Debian packages (libopencv-*-dev), which have
# headers and libraries but no CMake config.
find_package(OpenCV QUIET COMPONENTS core imgproc imgcodecs videoio video)
add_library(fslam_opencv INTERFACE)
add_library(fslam::opencv ALIAS fslam_opencv)
if(OpenCV_FOUND)
  target_link_libraries(fslam_opencv INTERFACE ${OpenCV_LIBS})
  target_include_directories(fslam_opencv INTERFACE ${OpenCV_INCLUDE_DIRS})
  message(STATUS "fslam: OpenCV ${OpenCV_VERSION} (config)")
else()
  find_path(FSLAM_OPENCV_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
  target_include_directories(fslam_opencv INTERFACE ${FSLAM_OPENCV_INCLUDE_DIR})
  foreach(component core imgproc imgcodecs videoio video)
    find_library(FSLAM_OPENCV_${component}_LIBRARY opencv_${component} REQUIRED)
    target_link_libraries(fslam_opencv INTERFACE ${FSLAM_OPENCV_${component}_LIBRARY})
  endforeach()
  message(STATUS "fslam: OpenCV from ${FSLAM_OPENCV_INCLUDE_DIR} (component packages)")
endif()
