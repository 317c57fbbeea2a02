# Both daemons' link over loopback (127.0.0.1 only): needs the host and firmware halves.
if(NOT (GRASP_BUILD_HOST AND GRASP_BUILD_FIRMWARE))
  return()
endif()
# Native only: its 1,000 connect cycles next to a heartbeating robot are a timing stress test
# that qemu-user (10-20x slower) cannot keep inside the 200 ms heartbeat; the link's aarch64
# code paths are covered by fw_link_test, host_link_test and link_fsm_test under qemu.
if(NOT CMAKE_CROSSCOMPILING)
  grasp_add_test(link_faults_test
    SOURCES link_faults_test.cpp
    LIBS grasp::host_link grasp::fw_link grasp::perception grasp::test_support)
endif()

grasp_add_test(link_fsm_test
  SOURCES link_fsm_test.cpp
  LIBS grasp::host_link grasp::fw_daemon grasp::control grasp::perception grasp::test_support)

# The fleet load and fault test: 16 emulated robots against grasp-host serve (a child process) with
# injected faults (fleet_load_test.cpp). ctest runs 20 s of it (GRASP_FLEET_SECONDS; 60 by hand).
if(TARGET grasp-host AND NOT CMAKE_CROSSCOMPILING)
  add_executable(fleet_load_test fleet_load_test.cpp)
  target_link_libraries(fleet_load_test PRIVATE grasp::test_fleet GTest::gtest GTest::gtest_main Threads::Threads)
  set_target_properties(fleet_load_test PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  target_compile_definitions(fleet_load_test PRIVATE GRASP_HOST_BINARY="$<TARGET_FILE:grasp-host>")
  add_dependencies(fleet_load_test grasp-host)
  add_test(NAME fleet_load_test COMMAND fleet_load_test)
  set_tests_properties(fleet_load_test PROPERTIES TIMEOUT 120 LABELS integration ENVIRONMENT "GRASP_FLEET_SECONDS=20")
endif()

# The real executables as processes (native only: they run the binaries directly).
if(TARGET grasp-host AND TARGET grasp-fw AND NOT CMAKE_CROSSCOMPILING)
  add_test(NAME daemons_process_test
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/daemons_test.sh $<TARGET_FILE:grasp-host> $<TARGET_FILE:grasp-fw>)
  set_tests_properties(daemons_process_test PROPERTIES TIMEOUT 180 LABELS integration)
  # Per-robot keys, the operator key and the namesake rule with the real daemons.
  add_test(NAME keys_process_test
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/keys_test.sh $<TARGET_FILE:grasp-host> $<TARGET_FILE:grasp-fw>)
  set_tests_properties(keys_process_test PROPERTIES TIMEOUT 120 LABELS integration)
endif()
# A short task to its end over loopback (./grasp demo's path), twice for determinism.
if(TARGET grasp-host AND TARGET grasp-fw AND TARGET grasp-bench AND NOT CMAKE_CROSSCOMPILING)
  add_test(NAME sim_task_process_test
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/sim_task_test.sh $<TARGET_FILE:grasp-host> $<TARGET_FILE:grasp-fw>
                   $<TARGET_FILE:grasp-bench>)
  set_tests_properties(sim_task_process_test PROPERTIES TIMEOUT 300 LABELS integration)
endif()

# docs/CONFIG.md names every key both daemons' check-config prints (and their defaults), and no key that is gone.
if(TARGET grasp-host AND TARGET grasp-fw AND TARGET grasp-bench AND NOT CMAKE_CROSSCOMPILING)
  add_test(NAME config_doc_test
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/config_doc_test.sh $<TARGET_FILE:grasp-fw>
                   $<TARGET_FILE:grasp-host> $<TARGET_FILE:grasp-bench> ${CMAKE_SOURCE_DIR})
  set_tests_properties(config_doc_test PROPERTIES TIMEOUT 60 LABELS integration)
endif()

# Packaging (cpack, dpkg-deb contents, install/remove as root, systemd-analyze verify). Pass the
# aarch64 build dir with -DGRASP_AARCH64_BUILD_DIR=... to check the firmware package too.
if(TARGET grasp-host AND NOT CMAKE_CROSSCOMPILING)
  set(GRASP_AARCH64_BUILD_DIR "" CACHE PATH "aarch64 build dir for packages_test (optional)")
  add_test(NAME packages_test
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/packages_test.sh ${CMAKE_BINARY_DIR} ${GRASP_AARCH64_BUILD_DIR})
  set_tests_properties(packages_test PROPERTIES TIMEOUT 300 LABELS packaging)
endif()

# ./grasp deploy against fake ssh/scp (no Pi, no cross build: --packages DIR with stand-in .debs).
if(NOT CMAKE_CROSSCOMPILING)
  add_test(NAME deploy_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/deploy_test.sh ${CMAKE_SOURCE_DIR})
  set_tests_properties(deploy_test PROPERTIES TIMEOUT 60 LABELS integration)
endif()

# grasp-host serve --record over a sim session, read back with @mcap/core under node.
if(TARGET grasp-host AND TARGET grasp-fw AND TARGET grasp-bench AND NOT CMAKE_CROSSCOMPILING)
  add_test(NAME mcap_record_process_test
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mcap_record_test.sh $<TARGET_FILE:grasp-host> $<TARGET_FILE:grasp-fw>
                   $<TARGET_FILE:grasp-bench> ${CMAKE_BINARY_DIR})
  set_tests_properties(mcap_record_process_test PROPERTIES TIMEOUT 300 LABELS integration)
endif()
