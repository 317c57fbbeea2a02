# Link round trip: build/<preset>/bench/bench_link. Figures: docs/PERFORMANCE.md § Link.
if(TARGET grasp_host_link AND TARGET grasp_fw_link)
  grasp_add_bench(bench_link SOURCES ${CMAKE_CURRENT_LIST_DIR}/link_roundtrip_bench.cpp
                  LIBS grasp::host_link grasp::fw_link grasp::hal grasp::perception grasp::test_support)
endif()
