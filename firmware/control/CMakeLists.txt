# grasp_control: pure control logic (controller, selection, task FSM with its object memory and
# search pattern, arm model, config).
# No I/O, no threads, no sockets, no logging: value in, value out, so it unit-tests fast
# natively and under qemu, and the RT loop can call it without surprises.

add_library(grasp_control
  src/types.cpp
  src/controller.cpp
  src/selection.cpp
  src/arm.cpp
  src/task_controller.cpp
  src/task_states_seek.cpp
  src/task_states_carry.cpp
  src/object_memory.cpp
  src/search_pattern.cpp
  src/table_point.cpp
  src/config.cpp
)
add_library(grasp::control ALIAS grasp_control)
target_include_directories(grasp_control PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(grasp_control PUBLIC grasp::proto grasp::proto_session Eigen3::Eigen nlohmann_json::nlohmann_json)
