# Wire-protocol fuzzing. Included by tests/fuzz/CMakeLists.txt when GRASP_FUZZ=ON:
# everything is compiled with -fsanitize=fuzzer-no-link,address, the harnesses link libFuzzer.
# Seeds: tests/fuzz/corpus/{decoder,messages}/, written by gen_fuzz_corpus.
foreach(_name decoder messages)
  add_executable(fuzz_${_name} ${CMAKE_CURRENT_LIST_DIR}/fuzz_${_name}.cpp)
  target_link_libraries(fuzz_${_name} PRIVATE grasp::proto)
  target_link_options(fuzz_${_name} PRIVATE -fsanitize=fuzzer)
  set_target_properties(fuzz_${_name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
endforeach()
# Not fuzz_*: ./grasp fuzz runs every bin/fuzz_* binary.
add_executable(gen_fuzz_corpus ${CMAKE_CURRENT_LIST_DIR}/gen_fuzz_corpus.cpp)
target_link_libraries(gen_fuzz_corpus PRIVATE grasp::proto)
set_target_properties(gen_fuzz_corpus PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
