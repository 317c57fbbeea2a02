grasp_add_test(host_link_test
  SOURCES server_test.cpp serve_config_test.cpp
  LIBS grasp_host_link grasp_perception)
# Shared test helpers (bounded waits) live with the firmware link tests.
target_include_directories(host_link_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../../firmware/link)
