# grasp_log: both daemons' logging set-up (journal sink under systemd, SPDLOG_LEVEL). In proto/
# because it is the one library the two daemons share; it holds no protocol.
add_library(grasp_log src/daemon_log.cpp)
add_library(grasp::log ALIAS grasp_log)
target_include_directories(grasp_log PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(grasp_log PUBLIC spdlog::spdlog)
if(TARGET grasp::systemd)
  target_link_libraries(grasp_log PRIVATE grasp::systemd)
  target_compile_definitions(grasp_log PRIVATE GRASP_HAVE_SYSTEMD=1)
endif()
