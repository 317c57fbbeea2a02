# grasp_proto_session (grasp::proto_session): the I/O-free link session core both daemons share:
# the handshake rules and keys, the initiator and responder state machines, the codecs of a
# connection, atomic stats counters, the heartbeat watchdog, reconnect backoff, the strict JSON reader
# and PSK loading. No sockets, no timers: times are inputs. Unit-tested in tests/unit/proto/session.
add_library(grasp_proto_session
  src/admission.cpp
  src/backoff.cpp
  src/codecs.cpp
  src/handshake.cpp
  src/initiator.cpp
  src/keys.cpp
  src/json_reader.cpp
  src/psk.cpp
  src/responder.cpp
  src/watchdog.cpp
)
add_library(grasp::proto_session ALIAS grasp_proto_session)
target_include_directories(grasp_proto_session PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(grasp_proto_session PUBLIC grasp::proto nlohmann_json::nlohmann_json PRIVATE OpenSSL::Crypto)
