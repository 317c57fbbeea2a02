# grasp_host_link: grasp-host's multi-robot link server (Boost.Asio) with per-robot sessions.

add_library(grasp_host_link
  src/operator_client.cpp
  src/serve_config.cpp
  src/server.cpp
  src/session.cpp
  src/session_handshake.cpp
  src/session_tx.cpp
  src/detector_service.cpp
)
add_library(grasp::host_link ALIAS grasp_host_link)
target_include_directories(grasp_host_link PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(grasp_host_link PUBLIC grasp::proto grasp::perception grasp::proto_session Boost::headers
                      Threads::Threads PRIVATE spdlog::spdlog)
target_compile_definitions(grasp_host_link PRIVATE BOOST_ASIO_NO_DEPRECATED)
