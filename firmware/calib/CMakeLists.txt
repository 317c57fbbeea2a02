# grasp_calib: shelf-image -> gantry homography (normalized DLT), its config section, place slots
# and the calibration inputs (jogged points, marker boards).
# Pure logic (Eigen + nlohmann-json), cross-builds for aarch64 so grasp-fw can use it.
add_library(grasp_calib src/homography.cpp src/place_slots.cpp src/shelf_inputs.cpp)
add_library(grasp::calib ALIAS grasp_calib)
target_include_directories(grasp_calib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(grasp_calib PUBLIC grasp::proto grasp::proto_session Eigen3::Eigen nlohmann_json::nlohmann_json)

# grasp_calib_cv: the OpenCV half (RANSAC fit, ArUco detection). Only where calib3d and aruco are
# found (cmake/GraspDependencies.cmake): not in the aarch64 cross build.
if(TARGET grasp::opencv_calib)
  add_subdirectory(cv)
endif()
