# unit/ mirrors the source tree; integration/ runs both daemons over loopback;
# bench/ holds Google Benchmark programs (not run by ctest); fuzz/ the libFuzzer harnesses;
# support/ the helpers they share (grasp_test_support).
if(GRASP_BUILD_BENCH)
  find_package(benchmark QUIET)
endif()

macro(grasp_tests_subdir dir)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endmacro()

if(GRASP_FUZZ)
  grasp_tests_subdir(fuzz)
  return()
endif()
if(GRASP_BUILD_TESTS OR GRASP_BUILD_BENCH)
  grasp_tests_subdir(support)
endif()
if(GRASP_BUILD_TESTS)
  grasp_tests_subdir(unit)
  grasp_tests_subdir(integration)
endif()
if(GRASP_BUILD_BENCH)
  grasp_tests_subdir(bench)
endif()
