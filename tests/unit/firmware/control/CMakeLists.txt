grasp_add_test(control_controller_test SOURCES controller_test.cpp selection_test.cpp arm_test.cpp LIBS grasp_control)
grasp_add_test(control_fsm_test SOURCES fsm_test.cpp LIBS grasp_control)
grasp_add_test(control_config_test SOURCES config_test.cpp LIBS grasp_control)
grasp_add_test(control_property_test SOURCES property_test.cpp LIBS grasp_control)
