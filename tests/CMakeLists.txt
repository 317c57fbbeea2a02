# unit/ mirrors the source tree; integration/ runs both daemons over loopback;
# bench/ holds Google Benchmark programs (not run by ctest); fuzz/ the libFuzzer harnesses;
# support/ the helpers they share (grasp_test_support).
if(GRASP_FUZZ)
  add_subdirectory(fuzz)
  return()
endif()
if(GRASP_BUILD_TESTS OR GRASP_BUILD_BENCH)
  add_subdirectory(support)
endif()
if(GRASP_BUILD_TESTS)
  add_subdirectory(unit)
  add_subdirectory(integration)
endif()
if(GRASP_BUILD_BENCH)
  add_subdirectory(bench)
endif()
