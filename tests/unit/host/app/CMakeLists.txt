# The grasp-host verbs as a user runs them: in-process through run_cli() (exit codes, stdout,
# stderr), and `serve`, which runs until a signal, as a child process on 127.0.0.1 (native
# only: the test starts the built binary directly).
grasp_add_test(host_app_test
  SOURCES cli_test.cpp check_config_test.cpp plan_test.cpp detect_test.cpp serve_task_test.cpp
  LIBS grasp::host_cli grasp::test_support)
if(NOT CMAKE_CROSSCOMPILING)
  target_compile_definitions(host_app_test PRIVATE GRASP_HOST_BIN="$<TARGET_FILE:grasp-host>")
  add_dependencies(host_app_test grasp-host)
endif()
# The gdino verbs load the plugin from build/lib/grasp (<test dir>/../lib/grasp).
if(TARGET grasp_gdino_plugin)
  add_dependencies(host_app_test grasp_gdino_plugin)
  target_compile_definitions(host_app_test PRIVATE GRASP_HAVE_GDINO_PLUGIN=1)
endif()
