grasp_add_test(experiments_test
  SOURCES latency_test.cpp ground_truth_test.cpp episode_test.cpp report_test.cpp scene_detector_test.cpp sort_score_test.cpp
          table_point_sim_test.cpp firmware_loop_test.cpp calibrate_test.cpp
  LIBS grasp::experiments)
