grasp_add_test(planner_compiler_test SOURCES compiler_test.cpp LIBS grasp::planner)
grasp_add_test(planner_workspace_test SOURCES workspace_test.cpp LIBS grasp::planner)
grasp_add_test(planner_validate_test SOURCES validate_test.cpp LIBS grasp::planner)
grasp_add_test(planner_llm_test SOURCES llm_test.cpp llm_robustness_test.cpp LIBS grasp::planner)
grasp_add_test(planner_rule_parser_test SOURCES rule_parser_test.cpp LIBS grasp::planner)

# The written test set, embedded so the binary runs without the source tree.
set(_set_file ${CMAKE_CURRENT_SOURCE_DIR}/instructions.jsonl)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_set_file})
file(READ ${_set_file} GRASP_INSTRUCTION_SET_TEXT)
configure_file(instructions_text.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/instructions_text.cpp @ONLY)
grasp_add_test(planner_testset_test SOURCES testset_test.cpp ${CMAKE_CURRENT_BINARY_DIR}/instructions_text.cpp
               LIBS grasp::planner nlohmann_json::nlohmann_json)
# The LLM-reply fuzz corpus, replayed through the harness's checks (tests/fuzz/llm_reply_harness.hpp).
grasp_add_test(planner_llm_reply_corpus_test SOURCES llm_reply_corpus_test.cpp LIBS grasp::planner)
target_include_directories(planner_llm_reply_corpus_test PRIVATE ${CMAKE_SOURCE_DIR}/tests/fuzz)
target_compile_definitions(planner_llm_reply_corpus_test PRIVATE
  GRASP_FUZZ_CORPUS_DIR="${CMAKE_SOURCE_DIR}/tests/fuzz/corpus")
