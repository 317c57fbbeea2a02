# grasp_test_support: the helpers the unit, integration and bench programs share (one link test
# peer, loopback sockets, bounded waits, child processes, temp dirs, the shared test task, a fake
# Detector). Header-only parts that need a host library (fake_detector.hpp: grasp_perception) are
# usable by the targets that link that library themselves.
add_library(grasp_test_support STATIC
  src/blocking_peer.cpp
  src/child_process.cpp
  src/socket.cpp)
add_library(grasp::test_support ALIAS grasp_test_support)
target_include_directories(grasp_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(grasp_test_support PUBLIC grasp::proto grasp::proto_session Threads::Threads)

if(GRASP_BUILD_TESTS)
  grasp_add_test(test_support_test SOURCES blocking_peer_test.cpp LIBS grasp::test_support)
endif()

# The fleet emulator (robots on threads, grasp-host serve as a child): tests/integration's load
# and fault test and tests/bench's bench_fleet. Separate so grasp_test_support needs no JPEG codec.
add_library(grasp_test_fleet STATIC src/fleet.cpp)
add_library(grasp::test_fleet ALIAS grasp_test_fleet)
target_link_libraries(grasp_test_fleet PUBLIC grasp::test_support PRIVATE grasp::image)
