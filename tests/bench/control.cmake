# Control tick cost: build/<preset>/bench/bench_control
if(TARGET grasp_control)
  grasp_add_bench(bench_control SOURCES ${CMAKE_CURRENT_LIST_DIR}/control_step_bench.cpp LIBS grasp::control)
endif()
