grasp_add_test(host_report_test
  SOURCES task_recorder_test.cpp
  LIBS grasp_host_report)
# The shared red-objects/top-shelf task lives with the firmware link tests.
target_include_directories(host_report_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../../firmware/link)
