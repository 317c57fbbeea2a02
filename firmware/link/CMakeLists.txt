# grasp_fw_link: the firmware's link client (Boost.Asio; its own thread), a thin adapter over
# proto/session. It depends only on proto/ and hal/'s LatestBox mailbox.

add_library(grasp_fw_link
  src/client_config.cpp
  src/client.cpp
  src/connection.cpp
  src/receive.cpp
  src/send_path.cpp
)
add_library(grasp::fw_link ALIAS grasp_fw_link)
target_include_directories(grasp_fw_link PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(grasp_fw_link PUBLIC grasp::proto grasp::proto_session grasp::hal Boost::headers
                      Threads::Threads
                      PRIVATE spdlog::spdlog)
target_compile_definitions(grasp_fw_link PRIVATE BOOST_ASIO_NO_DEPRECATED)
