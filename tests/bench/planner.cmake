# Planner benchmarks: embedded compile latency over the unit-test instruction set.
if(GRASP_BUILD_HOST AND TARGET grasp_planner)
  grasp_add_bench(planner_compile_bench SOURCES ${CMAKE_CURRENT_LIST_DIR}/planner_compile_bench.cpp LIBS grasp::planner)
  if(TARGET planner_compile_bench)
    target_include_directories(planner_compile_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/unit/host/planner)
  endif()
endif()
