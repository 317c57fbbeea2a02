# Small helpers so every component folder and its tests look the same.

# grasp_add_test(NAME [PREFIX p] SOURCES... LIBS...) -- one gtest binary, tests discovered per
# case (named "<p><Suite>.<Case>", so `ctest -R <p>` selects one component's tests).
# Under the aarch64 preset CMAKE_CROSSCOMPILING_EMULATOR makes ctest run it in qemu.
function(grasp_add_test name)
  cmake_parse_arguments(T "" "PREFIX" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main GTest::gmock Threads::Threads)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  # PRE_TEST discovery runs the binary at ctest time, not build time: cheaper under qemu.
  set(_prefix)
  if(T_PREFIX)
    set(_prefix TEST_PREFIX ${T_PREFIX})
  endif()
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 120 ${_prefix}
                       PROPERTIES TIMEOUT 300 LABELS unit)
endfunction()

# grasp_add_bench(NAME SOURCES... LIBS...) -- Google Benchmark program in build/<preset>/bench.
function(grasp_add_bench name)
  cmake_parse_arguments(B "" "" "SOURCES;LIBS" ${ARGN})
  if(NOT GRASP_BUILD_BENCH OR NOT TARGET benchmark::benchmark)
    return()
  endif()
  add_executable(${name} ${B_SOURCES})
  target_link_libraries(${name} PRIVATE ${B_LIBS} benchmark::benchmark Threads::Threads)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
endfunction()
