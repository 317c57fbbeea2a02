# Provides the imported target grasp::opencv (core, imgproc, and imgcodecs when available) and
# GRASP_OPENCV_HAVE_IMGCODECS.
# Debian splits OpenCV per module and ships OpenCVConfig.cmake only in the libopencv-dev
# meta package, which drags in VTK, MPI and Qt. The per-module -dev packages we install
# carry the headers and .so links, so fall back to finding those directly.
# imgcodecs is optional: Debian's libopencv-imgcodecs-dev:arm64 depends on libgdal32, which is
# not Multi-Arch: same, so it cannot be co-installed with the amd64 one, and natively it pulls
# GDAL's ~100 packages, which `./grasp demo` leaves out (render/ then encodes PNG with libpng,
# see mat_codec.hpp). `./grasp test` installs it, so the native test build has it.
if(TARGET grasp::opencv)
  return()
endif()
find_package(OpenCV 4 QUIET COMPONENTS core imgproc imgcodecs)
add_library(grasp::opencv INTERFACE IMPORTED)
if(OpenCV_FOUND)
  target_link_libraries(grasp::opencv INTERFACE ${OpenCV_LIBS})
  target_include_directories(grasp::opencv INTERFACE ${OpenCV_INCLUDE_DIRS})
  set(GRASP_OPENCV_HAVE_IMGCODECS TRUE)
else()
  find_path(GRASP_OPENCV_INCLUDE opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
  foreach(m core imgproc)
    find_library(GRASP_OPENCV_${m} opencv_${m} REQUIRED)
    target_link_libraries(grasp::opencv INTERFACE ${GRASP_OPENCV_${m}})
  endforeach()
  find_library(GRASP_OPENCV_imgcodecs opencv_imgcodecs)
  if(GRASP_OPENCV_imgcodecs)
    target_link_libraries(grasp::opencv INTERFACE ${GRASP_OPENCV_imgcodecs})
    set(GRASP_OPENCV_HAVE_IMGCODECS TRUE)
  else()
    set(GRASP_OPENCV_HAVE_IMGCODECS FALSE)
  endif()
  target_include_directories(grasp::opencv INTERFACE ${GRASP_OPENCV_INCLUDE})
  message(STATUS "OpenCV: per-module libraries under ${GRASP_OPENCV_INCLUDE} (imgcodecs: ${GRASP_OPENCV_HAVE_IMGCODECS})")
endif()
