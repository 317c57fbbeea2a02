# Mirrors the source tree: tests/unit/<component path>/ tests <component path>/.
set(_dirs proto)
if(GRASP_BUILD_FIRMWARE)
  list(APPEND _dirs firmware/control firmware/calib firmware/hal firmware/sim firmware/link firmware/app)
endif()
if(GRASP_BUILD_HOST)
  list(APPEND _dirs host/perception host/planner host/render host/link host/report host/record host/app)
endif()
if(GRASP_BUILD_HOST AND GRASP_BUILD_FIRMWARE AND NOT CMAKE_CROSSCOMPILING)  # experiments/ is native only
  list(APPEND _dirs experiments)
endif()
foreach(dir ${_dirs})
  add_subdirectory(${dir} ${CMAKE_CURRENT_BINARY_DIR}/${dir})
endforeach()
