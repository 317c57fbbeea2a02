grasp_add_test(fw_link_test
  SOURCES client_config_test.cpp client_test.cpp
  LIBS grasp::fw_link grasp::test_support)
