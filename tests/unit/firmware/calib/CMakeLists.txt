grasp_add_test(calib_test SOURCES homography_test.cpp place_slots_test.cpp shelf_inputs_test.cpp LIBS grasp::calib)
# The OpenCV half (RANSAC, ArUco boards): only where firmware/calib/cv is built (not aarch64).
if(TARGET grasp_calib_cv)
  grasp_add_test(calib_cv_test SOURCES robust_fit_test.cpp board_detect_test.cpp
                 LIBS grasp::calib_cv grasp::opencv_calib)
endif()
