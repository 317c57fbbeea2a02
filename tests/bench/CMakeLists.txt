# Benchmarks print figures; they are run by hand or by tools/, never by ctest.
# Each component adds its own file here.
file(GLOB _bench_lists CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
foreach(f ${_bench_lists})
  include(${f})
endforeach()
