# grasp_mcap: MCAP (https://mcap.dev) writer and reader, shared by the host's recorder and replay
# and the firmware's MCAP replay camera. Encoding over a Sink/Source; file.cpp is its only I/O.
add_library(grasp_mcap
  src/writer.cpp
  src/reader.cpp
  src/file.cpp
  src/foxglove.cpp
)
add_library(grasp::mcap ALIAS grasp_mcap)
target_include_directories(grasp_mcap PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(grasp_mcap PUBLIC grasp::proto)
