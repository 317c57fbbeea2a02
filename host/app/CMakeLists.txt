# grasp-host: the CLI verbs (detect, plan, serve, task) over perception, planner, render, the link
# server and the task report.
add_executable(grasp-host
  main.cpp
  cmd_detect.cpp
  cmd_plan.cpp
  cmd_serve.cpp
  cmd_task.cpp
)
target_compile_definitions(grasp-host PRIVATE GRASP_VERSION="${PROJECT_VERSION}")
target_link_libraries(grasp-host PRIVATE CLI11::CLI11 grasp_proto Threads::Threads)
target_link_libraries(grasp-host PRIVATE grasp_planner grasp_render)
# grasp_gdino carries GRASP_HAVE_TORCH=1 to this target when built.
target_link_libraries(grasp-host PRIVATE grasp_perception grasp_render grasp::opencv)
if(TARGET grasp_gdino)
  target_link_libraries(grasp-host PRIVATE grasp_gdino)
endif()
target_link_libraries(grasp-host PRIVATE grasp_host_link grasp_host_report spdlog::spdlog)
