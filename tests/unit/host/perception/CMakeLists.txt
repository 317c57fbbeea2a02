# Imported targets are directory-scoped, so bring OpenCV and TurboJPEG into this scope too.
include(GraspOpenCV)
pkg_check_modules(TURBOJPEG REQUIRED IMPORTED_TARGET libturbojpeg)

grasp_add_test(perception_test
  SOURCES similarity_test.cpp tokenizer_test.cpp gdino_text_test.cpp jpeg_test.cpp
          scene_state_test.cpp embedded_detector_test.cpp
  LIBS grasp_perception grasp::opencv PkgConfig::TURBOJPEG)
target_include_directories(perception_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
