grasp_add_test(host_report_test
  SOURCES task_recorder_test.cpp
  LIBS grasp_host_report grasp_test_support)
