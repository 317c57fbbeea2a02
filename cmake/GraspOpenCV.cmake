# Provides the imported target grasp::opencv (core, imgproc, imgcodecs).
# Debian splits OpenCV per module and ships OpenCVConfig.cmake only in the libopencv-dev
# meta package, which drags in VTK, MPI and Qt. The per-module -dev packages we install
# carry the headers and .so links, so fall back to finding those directly.
if(TARGET grasp::opencv)
  return()
endif()
find_package(OpenCV 4 QUIET COMPONENTS core imgproc imgcodecs)
add_library(grasp::opencv INTERFACE IMPORTED)
if(OpenCV_FOUND)
  target_link_libraries(grasp::opencv INTERFACE ${OpenCV_LIBS})
  target_include_directories(grasp::opencv INTERFACE ${OpenCV_INCLUDE_DIRS})
else()
  find_path(GRASP_OPENCV_INCLUDE opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
  foreach(m core imgproc imgcodecs)
    find_library(GRASP_OPENCV_${m} opencv_${m} REQUIRED)
    target_link_libraries(grasp::opencv INTERFACE ${GRASP_OPENCV_${m}})
  endforeach()
  target_include_directories(grasp::opencv INTERFACE ${GRASP_OPENCV_INCLUDE})
  message(STATUS "OpenCV: per-module libraries under ${GRASP_OPENCV_INCLUDE}")
endif()
