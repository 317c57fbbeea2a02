# libFuzzer harnesses: fuzz_<name> with seed corpus tests/fuzz/corpus/<name>/.
file(GLOB _fuzz_lists CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
foreach(f ${_fuzz_lists})
  include(${f})
endforeach()
