include(GraspOpenCV)  # GRASP_OPENCV_HAVE_IMGCODECS in this directory scope
# render_test checks pixels through cv::imdecode, so it needs imgcodecs (native builds).
if(GRASP_OPENCV_HAVE_IMGCODECS)
  grasp_add_test(render_test SOURCES render_test.cpp LIBS grasp::render)
endif()
grasp_add_test(render_codec_test SOURCES mat_codec_test.cpp LIBS grasp::render grasp::opencv grasp::turbojpeg)
if(GRASP_OPENCV_HAVE_IMGCODECS)
  target_compile_definitions(render_codec_test PRIVATE GRASP_TEST_IMGCODECS=1)
endif()
grasp_add_test(render_report_test SOURCES report_test.cpp LIBS grasp::render)
