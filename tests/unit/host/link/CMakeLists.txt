grasp_add_test(host_link_test
  SOURCES server_test.cpp serve_config_test.cpp detector_service_test.cpp fleet_identity_test.cpp
  LIBS grasp::host_link grasp::perception grasp::test_support)
