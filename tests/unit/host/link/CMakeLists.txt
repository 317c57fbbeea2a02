grasp_add_test(host_link_test
  SOURCES server_test.cpp serve_config_test.cpp
  LIBS grasp_host_link grasp_perception grasp_test_support)
