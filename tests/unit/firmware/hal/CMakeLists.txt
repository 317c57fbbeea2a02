grasp_add_test(hal_clock_test SOURCES clock_test.cpp LIBS grasp::hal)
grasp_add_test(hal_soft_pwm_test SOURCES soft_pwm_test.cpp LIBS grasp::hal)
grasp_add_test(hal_pca9685_test SOURCES pca9685_test.cpp LIBS grasp::hal)
grasp_add_test(hal_sysfs_pwm_test SOURCES sysfs_pwm_test.cpp LIBS grasp::hal grasp::test_support)
grasp_add_test(hal_replay_camera_test SOURCES replay_camera_test.cpp mcap_replay_camera_test.cpp
               LIBS grasp::hal grasp::mcap grasp::test_support)
grasp_add_test(hal_camera_selection_test SOURCES camera_selection_test.cpp LIBS grasp::hal)
if(TARGET grasp_hal_gpiod)
  grasp_add_test(hal_absent_device_test SOURCES absent_device_test.cpp LIBS grasp::hal_gpiod)
endif()
# Loading libcamera under qemu-user spins in its static initialisation, so this one is native only.
# It reruns itself as a child process (an abort in libcamera is then an exit status), and includes
# libcamera to show that a second CameraManager really aborts.
if(TARGET grasp_hal_libcamera AND NOT CMAKE_CROSSCOMPILING)
  grasp_add_test(hal_libcamera_absent_test SOURCES libcamera_absent_test.cpp
                 LIBS grasp::hal_libcamera grasp::libcamera grasp::test_support)
endif()
