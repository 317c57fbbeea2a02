grasp_add_test(proto_result_test SOURCES result_test.cpp LIBS grasp::proto)
grasp_add_test(proto_goal_test SOURCES goal_test.cpp LIBS grasp::proto)
target_compile_definitions(proto_goal_test PRIVATE GRASP_SCHEMA_DIR="${CMAKE_SOURCE_DIR}/proto/schema")
# One binary for the rules of proto/PROTOCOL.md, so RuleIndex can check every rule has a suite.
grasp_add_test(proto_wire_test SOURCES frame_test.cpp messages_test.cpp names_test.cpp rule_index_test.cpp
               detections_json_test.cpp
               LIBS grasp::proto OpenSSL::Crypto)
target_include_directories(proto_wire_test PRIVATE ${CMAKE_SOURCE_DIR}/tests/fuzz)
target_compile_definitions(proto_wire_test PRIVATE GRASP_PROTOCOL_MD="${CMAKE_SOURCE_DIR}/proto/PROTOCOL.md")
grasp_add_test(proto_corpus_replay_test SOURCES corpus_replay_test.cpp LIBS grasp::proto)
target_include_directories(proto_corpus_replay_test PRIVATE ${CMAKE_SOURCE_DIR}/tests/fuzz)
target_compile_definitions(proto_corpus_replay_test PRIVATE GRASP_FUZZ_CORPUS_DIR="${CMAKE_SOURCE_DIR}/tests/fuzz/corpus")
add_subdirectory(session)
add_subdirectory(image)
add_subdirectory(log)
add_subdirectory(mcap)
