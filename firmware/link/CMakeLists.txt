# grasp_link_handshake: the handshake rules both ends share (pure; proto + libcrypto).
# grasp_fw_link: the firmware's link client (Boost.Asio, header-only; its own thread).
find_package(Boost 1.74 REQUIRED)
find_package(spdlog REQUIRED)

add_library(grasp_link_handshake src/handshake.cpp src/json_fields.cpp)
target_include_directories(grasp_link_handshake PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(grasp_link_handshake PUBLIC grasp_proto nlohmann_json::nlohmann_json PRIVATE OpenSSL::Crypto)

add_library(grasp_fw_link
  src/backoff.cpp
  src/bridge.cpp
  src/client_config.cpp
  src/client.cpp
)
target_include_directories(grasp_fw_link PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(grasp_fw_link PUBLIC grasp_proto grasp_hal grasp_control grasp_calib grasp_link_handshake Boost::headers
                      Threads::Threads
                      PRIVATE spdlog::spdlog)
target_compile_definitions(grasp_fw_link PRIVATE BOOST_ASIO_NO_DEPRECATED)

# grasp_fw_daemon: `grasp-fw run` (cameras -> JPEG -> link; link -> mailboxes -> RT loop -> servo).
# Linked into grasp-fw by firmware/app (targets defined there and in sim/ are resolved at generate time).
add_library(grasp_fw_daemon src/daemon.cpp src/sim_lockstep.cpp)
target_include_directories(grasp_fw_daemon PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(grasp_fw_daemon PUBLIC grasp_fw_link PRIVATE grasp_fw_app grasp_sim_hal grasp_calib spdlog::spdlog)
target_compile_definitions(grasp_fw_daemon PRIVATE BOOST_ASIO_NO_DEPRECATED)
