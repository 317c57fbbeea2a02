grasp_add_test(control_controller_test PREFIX control. SOURCES controller_test.cpp selection_test.cpp arm_test.cpp LIBS grasp::control)
grasp_add_test(control_fsm_test PREFIX control. SOURCES fsm_test.cpp fsm_seek_test.cpp fsm_carry_test.cpp fsm_stations_test.cpp
               fsm_switch_test.cpp table_point_test.cpp LIBS grasp::control)
grasp_add_test(control_object_memory_test PREFIX control. SOURCES object_memory_test.cpp LIBS grasp::control)
grasp_add_test(control_search_pattern_test PREFIX control. SOURCES search_pattern_test.cpp LIBS grasp::control)
grasp_add_test(control_config_test PREFIX control. SOURCES config_test.cpp LIBS grasp::control)
target_compile_definitions(control_config_test PRIVATE
  GRASP_CONTROL_DEFAULT_CONFIG="${CMAKE_SOURCE_DIR}/firmware/control/default_config.json")
grasp_add_test(control_property_test PREFIX control. SOURCES property_test.cpp LIBS grasp::control)
grasp_add_test(control_alloc_test PREFIX control. SOURCES alloc_test.cpp LIBS grasp::control)
