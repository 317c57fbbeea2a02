# grasp_calib_cv: the shelf calibration's OpenCV half -- the RANSAC homography fit
# (cv::findHomography, calib3d) and ArUco marker detection in a shelf snapshot (contrib's aruco).
# Pure computation (images and points in, points and fits out), no I/O. Built only when
# grasp::opencv_calib is found; users check GRASP_HAVE_CALIB_CV (set PUBLIC here).
add_library(grasp_calib_cv src/robust_fit.cpp src/board_detect.cpp)
add_library(grasp::calib_cv ALIAS grasp_calib_cv)
target_include_directories(grasp_calib_cv PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(grasp_calib_cv PUBLIC grasp::calib grasp::image PRIVATE grasp::opencv_calib)
target_compile_definitions(grasp_calib_cv PUBLIC GRASP_HAVE_CALIB_CV=1)
