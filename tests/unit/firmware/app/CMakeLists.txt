grasp_add_test(app_histogram_test SOURCES histogram_test.cpp LIBS grasp::fw_app)
grasp_add_test(app_rt_loop_test SOURCES rt_loop_test.cpp LIBS grasp::fw_app grasp::test_support)
grasp_add_test(app_control_tick_test SOURCES control_tick_test.cpp LIBS grasp::fw_app)
grasp_add_test(app_loop_alloc_test SOURCES loop_alloc_test.cpp LIBS grasp::fw_app)
grasp_add_test(app_config_test SOURCES config_test.cpp LIBS grasp::fw_app)
# The whole daemon config file (firmware/link's load_daemon_config, shared by run/check-config/probe),
# including the shipped files.
grasp_add_test(app_daemon_config_test SOURCES daemon_config_test.cpp LIBS grasp::fw_daemon grasp::fw_app grasp::test_support)
target_compile_definitions(app_daemon_config_test PRIVATE
  GRASP_FW_EXAMPLE_CONFIG="${CMAKE_SOURCE_DIR}/firmware/app/example_config.json"
  GRASP_DEPLOY_FIRMWARE_CONFIG="${CMAKE_SOURCE_DIR}/deploy/config/firmware.json")
# `grasp-fw check-config` as a user runs it: exit codes, messages on stderr (native: runs the binary).
if(TARGET grasp-fw AND NOT CMAKE_CROSSCOMPILING)
  add_test(NAME app_check_config_cli_test
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_config_cli_test.sh $<TARGET_FILE:grasp-fw> ${CMAKE_SOURCE_DIR})
  set_tests_properties(app_check_config_cli_test PROPERTIES TIMEOUT 60 LABELS unit)
endif()
grasp_add_test(app_bench_loop_test SOURCES bench_loop_test.cpp LIBS grasp::fw_app grasp::test_support)
grasp_add_test(app_bridge_test SOURCES bridge_test.cpp LIBS grasp::fw_daemon)
grasp_add_test(app_reply_gate_test SOURCES reply_gate_test.cpp LIBS grasp::fw_daemon)
# The bring-up tools' logic: jogging, the servo calibration, the shelf fit (sim-free: fake servo,
# ManualClock).
grasp_add_test(app_calibrate_test SOURCES jog_test.cpp servo_calibration_test.cpp shelf_fit_test.cpp
               LIBS grasp::fw_calibrate)
# The bring-up verbs as a user runs them (jog, calibrate-servos, calibrate-shelf, check-config), sim servo.
if(TARGET grasp-fw AND NOT CMAKE_CROSSCOMPILING)
  add_test(NAME app_calibrate_cli_test
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/calibrate_cli_test.sh $<TARGET_FILE:grasp-fw> ${CMAKE_SOURCE_DIR})
  set_tests_properties(app_calibrate_cli_test PROPERTIES TIMEOUT 120 LABELS unit)
endif()
