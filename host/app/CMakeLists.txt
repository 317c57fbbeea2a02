# grasp-host executable: CLI verbs + (issue 6) the link server.
find_package(CLI11 REQUIRED)
add_executable(grasp-host
  main.cpp
  cmd_detect.cpp   # issue 4 (perception)
  cmd_plan.cpp     # issue 5 (planner)
  cmd_serve.cpp    # issue 6 (link)
  cmd_task.cpp     # issue 6 (link)
)
target_compile_definitions(grasp-host PRIVATE GRASP_VERSION="${PROJECT_VERSION}")
target_link_libraries(grasp-host PRIVATE CLI11::CLI11 grasp_proto Threads::Threads)
target_link_libraries(grasp-host PRIVATE grasp_planner grasp_render)  # issue 5 (plan verb)
# issue 4 (detect verb): grasp_gdino carries GRASP_HAVE_TORCH=1 to this target when built.
target_link_libraries(grasp-host PRIVATE grasp_perception grasp_render grasp::opencv)
if(TARGET grasp_gdino)
  target_link_libraries(grasp-host PRIVATE grasp_gdino)
endif()
# issue 6 (serve + task verbs): the link server and the operator client.
find_package(spdlog REQUIRED)
target_link_libraries(grasp-host PRIVATE grasp_host_link grasp_host_report spdlog::spdlog)
