# grasp_host_record: grasp-host serve --record (one MCAP file per robot session, a ServerObserver
# with its own writer thread) and the recordings' reading side for grasp-host replay.
add_library(grasp_host_record
  src/recording.cpp
  src/session_recorder.cpp
  src/compare.cpp
  src/recording_reader.cpp
)
add_library(grasp::host_record ALIAS grasp_host_record)
target_include_directories(grasp_host_record PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(grasp_host_record PUBLIC grasp::host_link grasp::mcap grasp::perception grasp::proto Threads::Threads
                      PRIVATE spdlog::spdlog nlohmann_json::nlohmann_json)
