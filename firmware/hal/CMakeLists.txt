# grasp_hal: narrow hardware interfaces (clock, servo, camera) and the backends that need no
# device library (soft-PWM logic, sysfs PWM, PCA9685 over i2c-dev, replay camera, the pure camera
# selection rules). JPEG/PNG codecs come from proto/image (grasp::image).
# Device-library backends are separate targets found via pkg-config: grasp_hal_gpiod (libgpiod)
# and grasp_hal_libcamera (libcamera). Both exist natively and for arm64 (multiarch).

add_library(grasp_hal
  src/clock.cpp
  src/servo.cpp
  src/soft_pwm.cpp
  src/pca9685.cpp
  src/sysfs_pwm.cpp
  src/replay_camera.cpp
  src/mcap_frame_source.cpp
  src/camera_selection.cpp
)
add_library(grasp::hal ALIAS grasp_hal)
target_include_directories(grasp_hal PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(grasp_hal PUBLIC grasp::proto grasp::image Threads::Threads PRIVATE grasp::mcap spdlog::spdlog)

if(TARGET grasp::gpiod)
  add_library(grasp_hal_gpiod src/gpiod_servo.cpp)
  add_library(grasp::hal_gpiod ALIAS grasp_hal_gpiod)
  target_link_libraries(grasp_hal_gpiod PUBLIC grasp::hal PRIVATE grasp::gpiod)
endif()

if(TARGET grasp::libcamera)
  add_library(grasp_hal_libcamera src/libcamera_manager.cpp src/libcamera_camera.cpp)
  add_library(grasp::hal_libcamera ALIAS grasp_hal_libcamera)
  target_link_libraries(grasp_hal_libcamera PUBLIC grasp::hal PRIVATE grasp::libcamera)
endif()
