# grasp_fw_app: the daemon's pieces (RT loop, control glue, config, backend factory, bench)
# and the grasp-fw executable. Uses hal/ interfaces and control/'s pure API.

add_library(grasp_fw_app
  src/histogram.cpp
  src/rt_loop.cpp
  src/control_tick.cpp
  src/config.cpp
  src/backends.cpp
  src/camera_report.cpp
  src/bench_loop.cpp
  src/safety.cpp
  src/pose_store.cpp
  src/output_gate.cpp
  src/watchdog.cpp
)
add_library(grasp::fw_app ALIAS grasp_fw_app)
target_include_directories(grasp_fw_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(grasp_fw_app PUBLIC grasp::hal grasp::mcap grasp::control nlohmann_json::nlohmann_json spdlog::spdlog fmt::fmt
                      Threads::Threads PRIVATE grasp::systemd)
if(TARGET grasp_hal_gpiod)
  target_link_libraries(grasp_fw_app PRIVATE grasp::hal_gpiod)
  target_compile_definitions(grasp_fw_app PRIVATE GRASP_HAVE_GPIOD=1)
endif()
if(TARGET grasp_hal_libcamera)
  target_link_libraries(grasp_fw_app PRIVATE grasp::hal_libcamera)
  target_compile_definitions(grasp_fw_app PRIVATE GRASP_HAVE_LIBCAMERA=1)
endif()

# grasp_fw_daemon: `grasp-fw run`'s wiring (cameras -> JPEG -> link; link -> TaskBridge ->
# mailboxes -> RT loop -> servo), the sim lockstep driver and its reply gate.
add_library(grasp_fw_daemon src/daemon.cpp src/daemon_stop.cpp src/daemon_safety.cpp src/daemon_config.cpp
                             src/daemon_backends.cpp src/bridge.cpp src/sim_lockstep.cpp)
add_library(grasp::fw_daemon ALIAS grasp_fw_daemon)
target_include_directories(grasp_fw_daemon PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(grasp_fw_daemon PUBLIC grasp::fw_app grasp::fw_link grasp::calib grasp::control grasp::log
                      PRIVATE grasp::sim_hal spdlog::spdlog)
target_compile_definitions(grasp_fw_daemon PRIVATE BOOST_ASIO_NO_DEPRECATED)

# grasp_fw_calibrate: the bring-up tools' logic -- jogging (jog.hpp), the servo calibration
# (servo_calibration.hpp) and the shelf fit (shelf_fit.hpp, shared with grasp-bench calibrate).
# The OpenCV half (RANSAC, marker boards) only where firmware/calib/cv is built.
add_library(grasp_fw_calibrate src/jog.cpp src/servo_calibration.cpp src/shelf_fit.cpp)
add_library(grasp::fw_calibrate ALIAS grasp_fw_calibrate)
target_include_directories(grasp_fw_calibrate PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(grasp_fw_calibrate PUBLIC grasp::fw_app grasp::calib grasp::control grasp::image
                      PRIVATE grasp::proto_session fmt::fmt)
if(TARGET grasp_calib_cv)
  target_link_libraries(grasp_fw_calibrate PRIVATE grasp::calib_cv)
endif()

add_executable(grasp-fw src/main.cpp src/cmd_common.cpp src/cmd_jog.cpp src/cmd_calibrate_shelf.cpp)
target_link_libraries(grasp-fw PRIVATE grasp::fw_app)
target_link_libraries(grasp-fw PRIVATE grasp::fw_daemon grasp::fw_calibrate grasp::sim_hal grasp::image)
if(TARGET CLI11::CLI11)
  target_link_libraries(grasp-fw PRIVATE CLI11::CLI11)
endif()
target_compile_definitions(grasp-fw PRIVATE GRASP_VERSION="${PROJECT_VERSION}")
# list-cameras and probe.
target_sources(grasp-fw PRIVATE src/cmd_cameras.cpp)
if(TARGET grasp_hal_libcamera)
  target_link_libraries(grasp-fw PRIVATE grasp::hal_libcamera)
  target_compile_definitions(grasp-fw PRIVATE GRASP_HAVE_LIBCAMERA=1)
endif()
