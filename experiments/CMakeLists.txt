# grasp_experiments: the in-process lockstep episode runner (sim World + the firmware's own loop,
# app::ControlTick on app::RtLoop over the sim's servo twin + the real host detector/similarity/
# planner), the paper's experiments, sim calibration and the demo report. grasp-bench is its CLI.
# Native only: it needs both halves.

add_library(grasp_experiments
  src/latency.cpp
  src/stats.cpp
  src/ground_truth.cpp
  src/sim_config.cpp
  src/scene_detector.cpp
  src/calibrate.cpp
  src/calibrate_board.cpp
  src/episode.cpp
  src/episode_build.cpp
  src/episode_run.cpp
  src/episode_score.cpp
  src/firmware_loop.cpp
  src/suites.cpp
  src/report.cpp
  src/demo.cpp
  src/fw_sim_config.cpp
  src/sort_score.cpp
)
add_library(grasp::experiments ALIAS grasp_experiments)
if(TARGET grasp_calib_cv)
  target_link_libraries(grasp_experiments PRIVATE grasp::calib_cv grasp::opencv_calib)
endif()
target_include_directories(grasp_experiments PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(grasp_experiments
  PUBLIC grasp::sim grasp::sim_hal grasp::control grasp::calib grasp::perception grasp::planner grasp::render grasp::proto
         grasp::fw_app grasp::fw_daemon grasp::fw_calibrate Eigen3::Eigen
  PRIVATE grasp::opencv Threads::Threads)

add_executable(grasp-bench app/main.cpp app/calibrate_command.cpp)
target_link_libraries(grasp-bench PRIVATE grasp::experiments grasp::opencv Threads::Threads)
if(TARGET CLI11::CLI11)
  target_link_libraries(grasp-bench PRIVATE CLI11::CLI11)
endif()
