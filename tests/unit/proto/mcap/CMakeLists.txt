grasp_add_test(proto_mcap_test SOURCES mcap_test.cpp foxglove_test.cpp LIBS grasp::mcap)
