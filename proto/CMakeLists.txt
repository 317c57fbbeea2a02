# grasp_proto: wire protocol + scene vocabulary shared by firmware and host.
# Depends only on nlohmann-json and OpenSSL libcrypto so it cross-builds cleanly.
add_library(grasp_proto
  src/result.cpp
  src/scene.cpp
  # -- goal state (issue 5) --
  src/goal.cpp
  # -- framing, codec, messages (issue 2) --
  src/frame.cpp
  src/hmac.cpp
  src/frame_tag.cpp
  src/messages.cpp
  src/detections_json.cpp
)
target_include_directories(grasp_proto PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(grasp_proto PUBLIC nlohmann_json::nlohmann_json PRIVATE OpenSSL::Crypto)
target_compile_definitions(grasp_proto PUBLIC
  GRASP_SCHEMA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/schema")

# -- framing CRC-32 (issue 2): zlib's crc32 when present, else a built-in table (same values).
find_package(ZLIB QUIET)
if(ZLIB_FOUND)
  target_link_libraries(grasp_proto PRIVATE ZLIB::ZLIB)
  target_compile_definitions(grasp_proto PRIVATE GRASP_PROTO_HAVE_ZLIB=1)
endif()
add_subdirectory(image)
