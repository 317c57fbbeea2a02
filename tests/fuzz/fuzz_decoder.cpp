// libFuzzer harness: the streaming Decoder (and the parsers behind it) on arbitrary bytes.
// Invariants (see proto_harness.hpp): no crash or sanitizer report, bounded buffer, the
// same results for one feed and for small chunks, stats agree, parsed messages re-encode.
#include <cstdio>
#include <cstdlib>

#include "proto_harness.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string problem = grasp::proto::fuzz::check_decoder(data, size);
  if (!problem.empty()) {
    std::fprintf(stderr, "fuzz_decoder invariant violated: %s\n", problem.c_str());
    std::abort();
  }
  return 0;
}
