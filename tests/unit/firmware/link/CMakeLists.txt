grasp_add_test(fw_link_test
  SOURCES backoff_test.cpp handshake_test.cpp client_config_test.cpp client_test.cpp reply_gate_test.cpp
  LIBS grasp_fw_link)
grasp_add_test(fw_bridge_test SOURCES bridge_test.cpp LIBS grasp_fw_link)
