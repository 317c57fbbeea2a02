grasp_add_test(proto_result_test SOURCES result_test.cpp LIBS grasp_proto)
grasp_add_test(proto_goal_test SOURCES goal_test.cpp LIBS grasp_proto)
# -- wire protocol (issue 2) --
grasp_add_test(proto_frame_test SOURCES frame_test.cpp LIBS grasp_proto OpenSSL::Crypto)
