# Render and stepping speed of the simulated world (firmware/sim).
if(TARGET grasp_sim)
  grasp_add_bench(sim_bench SOURCES ${CMAKE_CURRENT_LIST_DIR}/sim_bench.cpp LIBS grasp::sim)
endif()
