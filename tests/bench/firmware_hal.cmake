# hal/ micro-benchmarks: the firmware's JPEG encoder (grasp::image, reused) vs a fresh TurboJPEG
# handle+buffer per frame, LatestBox vs a mutex-protected slot.
if(TARGET grasp_hal)
  grasp_add_bench(firmware_hal_bench SOURCES ${CMAKE_CURRENT_LIST_DIR}/firmware_hal_bench.cpp
                  LIBS grasp::hal grasp::turbojpeg)
endif()
