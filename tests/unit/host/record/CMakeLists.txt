grasp_add_test(host_record_test SOURCES session_recorder_test.cpp compare_test.cpp LIBS grasp::host_record grasp::mcap)
