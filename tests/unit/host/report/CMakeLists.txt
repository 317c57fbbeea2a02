grasp_add_test(host_report_test
  SOURCES task_recorder_test.cpp
  LIBS grasp::host_report grasp::test_support)
