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
  GRASP_DEPLOY_FIRMWARE_CONFIG="${CMAKE_SOURCE_DIR}/deploy/config/firmware.json"
  GRASP_DEPLOY_FIRMWARE_UNIT="${CMAKE_SOURCE_DIR}/deploy/systemd/grasp-fw.service")
# `grasp-fw check-config` as a user runs it: exit codes, messages on stderr (native: runs the binary).
if(TARGET grasp-fw AND NOT CMAKE_CROSSCOMPILING)
  add_test(NAME app_check_config_cli_test
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_config_cli_test.sh $<TARGET_FILE:grasp-fw> ${CMAKE_SOURCE_DIR})
  set_tests_properties(app_check_config_cli_test PROPERTIES TIMEOUT 60 LABELS unit)
endif()
grasp_add_test(app_bench_loop_test SOURCES bench_loop_test.cpp LIBS grasp::fw_app grasp::test_support)
grasp_add_test(app_bridge_test SOURCES bridge_test.cpp LIBS grasp::fw_daemon)
grasp_add_test(app_reply_gate_test SOURCES reply_gate_test.cpp LIBS grasp::fw_daemon)
# `grasp-fw list-cameras` and `probe` run as child processes against the real libcamera (native
# only: the binary runs directly, and libcamera spins under qemu-user).
if(TARGET grasp-fw AND TARGET grasp_hal_libcamera AND NOT CMAKE_CROSSCOMPILING)
  grasp_add_test(app_cameras_cli_test SOURCES cameras_cli_test.cpp LIBS grasp::image grasp::test_support nlohmann_json::nlohmann_json)
  add_dependencies(app_cameras_cli_test grasp-fw)
  target_compile_definitions(app_cameras_cli_test PRIVATE
    GRASP_FW_BINARY="$<TARGET_FILE:grasp-fw>"
    GRASP_DEPLOY_FIRMWARE_CONFIG="${CMAKE_SOURCE_DIR}/deploy/config/firmware.json"
    GRASP_EXAMPLE_FIRMWARE_CONFIG="${CMAKE_SOURCE_DIR}/firmware/app/example_config.json")
endif()
# list-cameras' format over described cameras (no libcamera needed).
grasp_add_test(app_camera_report_test SOURCES camera_report_test.cpp LIBS grasp::fw_app)
# Safe start and stop through the servo twin on a ManualClock; the pose file; the systemd watchdog
# against a fake NOTIFY_SOCKET.
grasp_add_test(app_safe_start_stop_test SOURCES safe_start_stop_test.cpp LIBS grasp::fw_daemon grasp::fw_app grasp::sim_hal)
grasp_add_test(app_pose_store_test SOURCES pose_store_test.cpp LIBS grasp::fw_app grasp::test_support)
grasp_add_test(app_watchdog_test SOURCES watchdog_test.cpp LIBS grasp::fw_app grasp::test_support)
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
