// libFuzzer harness: the typed message parsers on arbitrary payloads. A payload that parses
// must re-encode to something that parses to the same message (and a Frame byte-for-byte).
#include <cstdio>
#include <cstdlib>

#include "proto_harness.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string problem = grasp::proto::fuzz::check_messages(data, size);
  if (!problem.empty()) {
    std::fprintf(stderr, "fuzz_messages invariant violated: %s\n", problem.c_str());
    std::abort();
  }
  return 0;
}
