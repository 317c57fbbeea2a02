# grasp_hal: narrow hardware interfaces (clock, servo, camera) and the backends that need no
# device library (soft-PWM logic, sysfs PWM, PCA9685 over i2c-dev, replay camera). JPEG/PNG
# codecs come from proto/image (grasp::image).
# Device-library backends are separate targets found via pkg-config: grasp_hal_gpiod (libgpiod)
# and grasp_hal_libcamera (libcamera). Both exist natively and for arm64 (multiarch).

add_library(grasp_hal
  src/clock.cpp
  src/servo.cpp
  src/soft_pwm.cpp
  src/pca9685.cpp
  src/sysfs_pwm.cpp
  src/replay_camera.cpp
)
target_include_directories(grasp_hal PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(grasp_hal PUBLIC grasp_proto grasp::image Threads::Threads PRIVATE spdlog::spdlog)

if(TARGET grasp::gpiod)
  add_library(grasp_hal_gpiod src/gpiod_servo.cpp)
  target_link_libraries(grasp_hal_gpiod PUBLIC grasp_hal PRIVATE grasp::gpiod)
endif()

if(TARGET grasp::libcamera)
  add_library(grasp_hal_libcamera src/libcamera_camera.cpp)
  target_link_libraries(grasp_hal_libcamera PUBLIC grasp_hal PRIVATE grasp::libcamera)
endif()
