grasp_add_test(render_test SOURCES render_test.cpp LIBS grasp_render)
