grasp_add_test(calib_test SOURCES homography_test.cpp place_slots_test.cpp LIBS grasp::calib)
