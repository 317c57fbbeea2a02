# grasp-host: the CLI verbs (one cmd_<verb>.cpp each) in grasp_host_cli, which the executable and
# the host/app tests link; main.cpp only calls run_cli() (cli.hpp).
add_library(grasp_host_cli STATIC
  cli.cpp
  cmd_check_config.cpp
  cmd_detect.cpp
  cmd_keys.cpp
  cmd_plan.cpp
  cmd_serve.cpp
  cmd_replay.cpp
  cmd_task.cpp
  detector_setup.cpp
  serve_args.cpp)
add_library(grasp::host_cli ALIAS grasp_host_cli)
target_include_directories(grasp_host_cli INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(grasp_host_cli PRIVATE GRASP_VERSION="${PROJECT_VERSION}")
target_link_libraries(grasp_host_cli PUBLIC CLI11::CLI11 grasp::proto Threads::Threads)
target_link_libraries(grasp_host_cli PUBLIC grasp::planner grasp::render)  # plan
# detect and serve: the embedded and kserve detectors are linked in; gdino (libtorch) is the plugin
# libgrasp_gdino.so, dlopen()ed at run time (detector_setup.cpp), so the binary never links Torch.
target_link_libraries(grasp_host_cli PUBLIC grasp::perception grasp::kserve grasp::render grasp::opencv
                                     PRIVATE ${CMAKE_DL_LIBS})
# The installed plugin's directory (the package's /usr/lib/grasp), after <exe>/../lib/grasp.
target_compile_definitions(grasp_host_cli PRIVATE GRASP_PLUGIN_LIBDIR="/usr/lib/grasp")
# serve and task: the link server and the operator client.
target_link_libraries(grasp_host_cli PUBLIC grasp::host_link grasp::host_report grasp::host_record grasp::log spdlog::spdlog)

add_executable(grasp-host main.cpp)
target_link_libraries(grasp-host PRIVATE grasp::host_cli)
