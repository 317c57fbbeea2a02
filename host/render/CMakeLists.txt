# grasp_render: goal-state and annotated-frame pictures (PNG) with OpenCV core/imgproc.
# File I/O goes through OpenCV's imgcodecs when the build has it (native), else through
# grasp::image's libpng + libjpeg-turbo codecs (mat_codec.cpp adapts cv::Mat; the arm64 cross
# build). mat_codec.cpp is compiled in both, so its native tests cover the arm64 path too.
add_library(grasp_render src/render.cpp src/report.cpp src/mat_codec.cpp)
add_library(grasp::render ALIAS grasp_render)
target_include_directories(grasp_render PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(grasp_render PUBLIC grasp::proto grasp::image grasp::opencv)
if(GRASP_OPENCV_HAVE_IMGCODECS)
  target_compile_definitions(grasp_render PRIVATE GRASP_RENDER_IMGCODECS=1)
else()
  target_compile_definitions(grasp_render PRIVATE GRASP_RENDER_IMGCODECS=0)
endif()
