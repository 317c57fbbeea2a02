grasp_add_test(proto_result_test SOURCES result_test.cpp LIBS grasp_proto)
