# Tests of firmware/sim: world geometry and rendering, servo dynamics and wrist un-mixing,
# the grasp model, scenarios per level, determinism, detector error injection, hal backends.
# Images are small (<= 160x120) so the suite stays quick under qemu.
grasp_add_test(sim_servo_test SOURCES servo_test.cpp LIBS grasp::sim)
grasp_add_test(sim_render_test SOURCES render_test.cpp LIBS grasp::sim)
grasp_add_test(sim_render_golden_test SOURCES render_golden_test.cpp LIBS grasp::sim)
grasp_add_test(sim_grasp_test SOURCES grasp_test.cpp LIBS grasp::sim)
grasp_add_test(sim_scenario_test SOURCES scenario_test.cpp LIBS grasp::sim)
grasp_add_test(sim_determinism_test SOURCES determinism_test.cpp LIBS grasp::sim)
grasp_add_test(sim_detection_noise_test SOURCES detection_noise_test.cpp LIBS grasp::sim)
if(TARGET grasp_sim_hal)
  grasp_add_test(sim_hal_test SOURCES sim_hal_test.cpp LIBS grasp::sim_hal)
endif()
if(GRASP_HAVE_MUJOCO)
  grasp_add_test(sim_mujoco_test SOURCES mujoco_test.cpp LIBS grasp::sim)
endif()
