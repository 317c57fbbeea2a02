# Fleet throughput: build/<preset>/bench/bench_fleet (emulated robots against grasp-host serve as a
# child process). Figures: docs/PERFORMANCE.md § Fleet.
if(TARGET grasp-host AND TARGET grasp_test_fleet AND NOT CMAKE_CROSSCOMPILING)
  grasp_add_bench(bench_fleet SOURCES ${CMAKE_CURRENT_LIST_DIR}/fleet_bench.cpp LIBS grasp::test_fleet)
  if(TARGET bench_fleet)
    target_compile_definitions(bench_fleet PRIVATE GRASP_HOST_BINARY="$<TARGET_FILE:grasp-host>")
    add_dependencies(bench_fleet grasp-host)
  endif()
endif()
