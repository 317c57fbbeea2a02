grasp_add_test(proto_log_test SOURCES daemon_log_test.cpp LIBS grasp::log)
