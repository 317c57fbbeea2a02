# LLM-reply fuzzing (host/planner). Included by tests/fuzz/CMakeLists.txt when GRASP_FUZZ=ON; the
# fuzz preset builds no host, so the top-level CMakeLists adds host/planner alone for it.
# Seeds: tests/fuzz/corpus/llm_reply/ (hand-written, committed).
if(TARGET grasp::planner)
  add_executable(fuzz_llm_reply ${CMAKE_CURRENT_LIST_DIR}/fuzz_llm_reply.cpp)
  target_link_libraries(fuzz_llm_reply PRIVATE grasp::planner)
  target_link_options(fuzz_llm_reply PRIVATE -fsanitize=fuzzer)
  set_target_properties(fuzz_llm_reply PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
endif()
