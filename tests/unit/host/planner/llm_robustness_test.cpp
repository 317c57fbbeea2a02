// The LLM client against what a misbehaving model or a careless config sends: text that cuts
// badly, an API key bound for a plain-http host, a transport that throws.
#include <gtest/gtest.h>

#include <chrono>
#include <memory>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

#include "grasp/planner/llm_planner.hpp"
#include "grasp/planner/planner.hpp"
#include "llm_harness.hpp"

namespace grasp::planner {
namespace {

using nlohmann::json;
using namespace llm_testing;

TEST(LlmPlanner, RepairsAProseReplyWithAMultiByteCharacterAtTheExcerptCut) {
  Harness h;
  // "é" takes bytes 79 and 80: an excerpt cut at byte 80 would split it, and the repair
  // prompt (JSON) would then not be valid UTF-8.
  const std::string prose = std::string(79, 'a') + "\xC3\xA9 is what I would put on the top shelf, of course.";
  h.server.script(ok_content(prose));
  h.server.script(ok_content(valid_goal_text()));
  auto p = h.planner();
  auto g = p.plan(kInstruction);
  ASSERT_TRUE(g.ok()) << g.error().describe();
  const auto reqs = h.server.requests();
  ASSERT_EQ(reqs.size(), 2u);
  const json repair = json::parse(reqs[1].body);
  const std::string shown = repair["messages"].back()["content"];
  EXPECT_NE(shown.find("reply is not JSON: \"" + std::string(79, 'a') + "..."), std::string::npos) << shown;
}

// Counts requests and answers each with what it was given (or throws).
class FakeHttp : public HttpClient {
 public:
  explicit FakeHttp(int* calls, bool throws = false) : calls_(calls), throws_(throws) {}
  Result<HttpResponse> post(const HttpRequest&) override {
    ++*calls_;
    if (throws_) throw std::runtime_error("fake transport blew up");
    return make_error(ErrorCode::kIo, "fake: no server");
  }

 private:
  int* calls_;
  bool throws_;
};

TEST(LlmPlanner, RefusesToSendAnApiKeyOverPlainHttpToAnotherHost) {
  LlmConfig c;
  c.base_url = "http://10.1.2.3:8080";
  c.api_key = "sk-secret";
  int calls = 0;
  LlmPlanner p(c, default_workspace(), std::make_unique<FakeHttp>(&calls), [](std::chrono::milliseconds) {});
  auto g = p.plan(kInstruction);
  ASSERT_FALSE(g.ok());
  EXPECT_EQ(g.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(g.error().message.find("refusing to send the API key in clear text to 10.1.2.3"), std::string::npos)
      << g.error().message;
  EXPECT_EQ(calls, 0);
}

TEST(LlmConfig, AllowsAnApiKeyOverHttpsOrToALoopbackServerOnly) {
  LlmConfig c;
  c.api_key = "sk-secret";
  for (const char* ok : {"https://api.openai.com", "http://127.0.0.1:8080", "http://localhost:11434/v1",
                         "http://[::1]:8000", "http://user@127.0.0.5"}) {
    c.base_url = ok;
    EXPECT_TRUE(check_key_transport(c).ok()) << ok;
  }
  for (const char* bad : {"http://192.168.1.20:8080", "http://llm.example.com", "http://127.0.0.1.example.com"}) {
    c.base_url = bad;
    EXPECT_FALSE(check_key_transport(c).ok()) << bad;
  }
  c.api_key.clear();
  c.base_url = "http://192.168.1.20:8080";
  EXPECT_TRUE(check_key_transport(c).ok()) << "no key, nothing to leak";
}

TEST(Plan, FallbackCatchesAnExceptionFromTheLlmPlanner) {
  int calls = 0;
  LlmConfig c;
  c.base_url = "http://127.0.0.1:9";
  LlmPlanner p(c, default_workspace(), std::make_unique<FakeHttp>(&calls, /*throws=*/true),
               [](std::chrono::milliseconds) {});
  auto out = plan(kInstruction, PlannerConfig{}, PlannerKind::kLlm, /*fallback_to_rules=*/true, &p);
  ASSERT_TRUE(out.ok()) << out.error().describe();
  EXPECT_EQ(out->used, PlannerKind::kRules);
  ASSERT_TRUE(out->llm_error);
  EXPECT_NE(out->llm_error->message.find("unexpected exception: fake transport blew up"), std::string::npos);
  auto without = plan(kInstruction, PlannerConfig{}, PlannerKind::kLlm, /*fallback_to_rules=*/false, &p);
  ASSERT_FALSE(without.ok());
  EXPECT_EQ(without.error().code, ErrorCode::kInternal);
}

}  // namespace
}  // namespace grasp::planner
