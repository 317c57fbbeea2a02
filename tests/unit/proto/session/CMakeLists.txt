grasp_add_test(proto_session_test
  SOURCES backoff_test.cpp config_rules_test.cpp counters_test.cpp handshake_test.cpp handshake_fsm_test.cpp
          identity_test.cpp json_reader_test.cpp
  LIBS grasp::proto_session OpenSSL::Crypto)
