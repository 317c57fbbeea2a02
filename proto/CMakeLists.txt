# grasp_proto: wire protocol + scene vocabulary shared by firmware and host.
# Depends only on nlohmann-json and OpenSSL libcrypto so it cross-builds cleanly.
add_library(grasp_proto
  src/result.cpp
  src/scene.cpp
  src/goal.cpp
  src/frame.cpp
  src/hmac.cpp
  src/frame_tag.cpp
  src/messages.cpp
  src/names.cpp
  src/detections_json.cpp
)
add_library(grasp::proto ALIAS grasp_proto)
target_include_directories(grasp_proto PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(grasp_proto PUBLIC nlohmann_json::nlohmann_json PRIVATE OpenSSL::Crypto)

# Framing CRC-32: zlib's crc32 when present, else a built-in table (same values).
if(ZLIB_FOUND)
  target_link_libraries(grasp_proto PRIVATE ZLIB::ZLIB)
  target_compile_definitions(grasp_proto PRIVATE GRASP_PROTO_HAVE_ZLIB=1)
endif()

add_subdirectory(session)
add_subdirectory(image)
add_subdirectory(log)
add_subdirectory(mcap)
