grasp_add_test(experiments_test
  SOURCES latency_test.cpp ground_truth_test.cpp episode_test.cpp report_test.cpp scene_detector_test.cpp sort_score_test.cpp
          table_point_sim_test.cpp firmware_loop_test.cpp selection_order_test.cpp calibrate_test.cpp
  LIBS grasp::experiments)
# grasp-bench calibrate and grasp-fw calibrate-shelf give the same figures on the same data.
if(TARGET grasp-fw AND TARGET grasp-bench)
  add_test(NAME experiments_calibrate_cli_test
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/calibrate_cli_test.sh $<TARGET_FILE:grasp-bench>
                   $<TARGET_FILE:grasp-fw> ${CMAKE_SOURCE_DIR})
  set_tests_properties(experiments_calibrate_cli_test PROPERTIES TIMEOUT 120 LABELS unit)
endif()
