# grasp_host_report: the task report grasp-host serve --report writes (a ServerObserver).
add_library(grasp_host_report src/task_recorder.cpp)
add_library(grasp::host_report ALIAS grasp_host_report)
target_include_directories(grasp_host_report PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(grasp_host_report PUBLIC grasp::host_link grasp::perception grasp::render grasp::proto
                      nlohmann_json::nlohmann_json)
