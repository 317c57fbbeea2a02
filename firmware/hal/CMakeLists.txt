# grasp_hal: narrow hardware interfaces (clock, servo, camera) and the backends that need no
# device library (soft-PWM logic, sysfs PWM, PCA9685 over i2c-dev, replay camera). JPEG/PNG
# codecs come from proto/image (grasp::image).
# Device-library backends are separate targets found via pkg-config: grasp_hal_gpiod (libgpiod)
# and grasp_hal_libcamera (libcamera). Both exist natively and for arm64 (multiarch).
find_package(PkgConfig REQUIRED)
find_package(spdlog REQUIRED)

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

pkg_check_modules(GPIOD IMPORTED_TARGET libgpiod)
if(GPIOD_FOUND)
  add_library(grasp_hal_gpiod src/gpiod_servo.cpp)
  target_link_libraries(grasp_hal_gpiod PUBLIC grasp_hal PRIVATE PkgConfig::GPIOD)
else()
  message(STATUS "grasp_hal: libgpiod not found, no gpiod soft-PWM backend")
endif()

pkg_check_modules(LIBCAMERA IMPORTED_TARGET libcamera)
if(LIBCAMERA_FOUND)
  add_library(grasp_hal_libcamera src/libcamera_camera.cpp)
  target_link_libraries(grasp_hal_libcamera PUBLIC grasp_hal PRIVATE PkgConfig::LIBCAMERA)
else()
  message(STATUS "grasp_hal: libcamera not found, no libcamera camera backend")
endif()
