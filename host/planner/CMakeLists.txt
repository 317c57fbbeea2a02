# grasp_planner: language -> goal state. Pure logic (workspace geometry, rule compiler,
# schema and workspace validation, prompt building) plus the OpenAI-compatible LLM client,
# whose only I/O is behind the HttpClient interface (libcurl implementation here).

# The goal-state schema is embedded so the binary does not depend on the source tree.
set(_schema_file ${PROJECT_SOURCE_DIR}/proto/schema/goal_state.schema.json)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_schema_file})
file(READ ${_schema_file} GRASP_GOAL_SCHEMA_TEXT)
configure_file(src/schema_text.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/schema_text.cpp @ONLY)

add_library(grasp_planner
  src/workspace.cpp
  src/lexicon.cpp
  src/lexicon_words.cpp
  src/rule_parser.cpp
  src/rule_objects.cpp
  src/rule_places.cpp
  src/rule_lowering.cpp
  src/rule_compiler.cpp
  src/validate.cpp
  src/curl_client.cpp
  src/llm_planner.cpp
  src/planner.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/schema_text.cpp
)
add_library(grasp::planner ALIAS grasp_planner)
target_include_directories(grasp_planner PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                         PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(grasp_planner PUBLIC grasp::proto nlohmann_json::nlohmann_json PRIVATE grasp::proto_session CURL::libcurl Threads::Threads)
