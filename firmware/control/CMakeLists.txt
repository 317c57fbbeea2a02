# grasp_control: pure control logic (controller, selection, task FSM, arm model, config).
# No I/O, no threads, no sockets, no logging: value in, value out, so it unit-tests fast
# natively and under qemu, and the RT loop can call it without surprises.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)

add_library(grasp_control
  src/types.cpp
  src/controller.cpp
  src/selection.cpp
  src/arm.cpp
  src/task_controller.cpp
  src/table_point.cpp
  src/config.cpp
)
target_include_directories(grasp_control PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(grasp_control PUBLIC grasp_proto grasp_proto_session Eigen3::Eigen nlohmann_json::nlohmann_json)
target_compile_definitions(grasp_control PUBLIC
  GRASP_CONTROL_DEFAULT_CONFIG="${CMAKE_CURRENT_SOURCE_DIR}/default_config.json")
