// libFuzzer harness: a language model's reply, parsed into a goal state (goal_from_reply) and
// run through the whole LLM planner with a canned HTTP client. Invariants: llm_reply_harness.hpp.
#include <cstdio>
#include <cstdlib>

#include "llm_reply_harness.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string problem = grasp::planner::fuzz::check_llm_reply(data, size);
  if (!problem.empty()) {
    std::fprintf(stderr, "fuzz_llm_reply invariant violated: %s\n", problem.c_str());
    std::abort();
  }
  return 0;
}
