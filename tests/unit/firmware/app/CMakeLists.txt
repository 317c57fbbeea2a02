grasp_add_test(app_histogram_test SOURCES histogram_test.cpp LIBS grasp_fw_app)
grasp_add_test(app_rt_loop_test SOURCES rt_loop_test.cpp LIBS grasp_fw_app)
grasp_add_test(app_control_tick_test SOURCES control_tick_test.cpp LIBS grasp_fw_app)
grasp_add_test(app_loop_alloc_test SOURCES loop_alloc_test.cpp LIBS grasp_fw_app)
grasp_add_test(app_config_test SOURCES config_test.cpp LIBS grasp_fw_app)
target_compile_definitions(app_config_test PRIVATE
  GRASP_FW_EXAMPLE_CONFIG="${CMAKE_SOURCE_DIR}/firmware/app/example_config.json")
grasp_add_test(app_bench_loop_test SOURCES bench_loop_test.cpp LIBS grasp_fw_app)
