# grasp_host_report: the task report grasp-host serve --report writes (a ServerObserver).
add_library(grasp_host_report src/task_recorder.cpp)
target_include_directories(grasp_host_report PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(grasp_host_report PUBLIC grasp_host_link grasp_perception grasp_render grasp_proto
                      nlohmann_json::nlohmann_json)
