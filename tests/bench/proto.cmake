# Wire-protocol throughput: build/<preset>/bench/bench_proto
grasp_add_bench(bench_proto SOURCES ${CMAKE_CURRENT_LIST_DIR}/proto_bench.cpp LIBS grasp::proto)
