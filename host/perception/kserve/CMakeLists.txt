# grasp_kserve: the network edge of the "kserve" detector (libcurl to a KServe v2 server). The
# protocol itself (request bodies, reply parsing, metadata check) is pure code in grasp_perception.
add_library(grasp_kserve src/curl_transport.cpp src/kserve_detector.cpp)
add_library(grasp::kserve ALIAS grasp_kserve)
target_include_directories(grasp_kserve PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(grasp_kserve PUBLIC grasp::perception PRIVATE CURL::libcurl Threads::Threads)
