# grasp_render: goal-state and annotated-frame pictures (PNG) with OpenCV core/imgproc/imgcodecs.
add_library(grasp_render src/render.cpp)
target_include_directories(grasp_render PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(grasp_render PUBLIC grasp_proto grasp::opencv)
