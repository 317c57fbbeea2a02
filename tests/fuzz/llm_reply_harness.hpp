#pragma once
// The LLM-reply fuzz check, shared by fuzz_llm_reply (libFuzzer) and the corpus replay test
// (tests/unit/host/planner/llm_reply_corpus_test.cpp). One input is a model's reply, run three ways:
//   1. goal_from_reply() on it as the message content;
//   2. LlmPlanner::plan() with a fake HTTP client answering it as the content of every chat
//      completion (the first answer and the repair round, whose prompt quotes an excerpt of it);
//   3. LlmPlanner::plan() with it as the whole HTTP response body.
// Invariants: nothing throws; a goal that is accepted passes the wire's label limit and survives
// to_json -> goal_state_from_json unchanged; an error message is valid UTF-8 (it is quoted into
// JSON prompts and logs). check_llm_reply returns "" or what went wrong.
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "grasp/planner/http.hpp"
#include "grasp/planner/llm_planner.hpp"
#include "grasp/planner/validate.hpp"
#include "grasp/planner/workspace.hpp"

namespace grasp::planner::fuzz {

inline constexpr const char* kFuzzInstruction = "Place the blue objects on the top shelf";

// Answers every POST with the same body (no network).
class CannedHttp final : public HttpClient {
 public:
  explicit CannedHttp(std::string body) : body_(std::move(body)) {}
  Result<HttpResponse> post(const HttpRequest&) override {
    HttpResponse r;
    r.status = 200;
    r.body = body_;
    return r;
  }

 private:
  std::string body_;
};

inline bool valid_utf8(std::string_view s) {
  std::size_t i = 0;
  while (i < s.size()) {
    const auto c = static_cast<unsigned char>(s[i]);
    std::size_t n = c < 0x80 ? 1 : (c >> 5) == 0x6 ? 2 : (c >> 4) == 0xE ? 3 : (c >> 3) == 0x1E ? 4 : 0;
    if (n == 0 || i + n > s.size()) return false;
    for (std::size_t k = 1; k < n; ++k) {
      if ((static_cast<unsigned char>(s[i + k]) & 0xC0u) != 0x80u) return false;
    }
    i += n;
  }
  return true;
}

inline std::string check_goal(const Result<GoalState>& g, const char* how) {
  if (!g.ok()) {
    // Errors may quote the reply; the excerpt must not cut a character (nor pass one through
    // that was invalid in the first place, which nlohmann would refuse to dump).
    if (!valid_utf8(g.error().message)) return std::string(how) + ": error message is not valid UTF-8";
    return "";
  }
  if (Status s = check_label_limits(*g); !s) return std::string(how) + ": accepted a goal the wire refuses";
  auto back = goal_state_from_json(to_json(*g));
  if (!back.ok()) return std::string(how) + ": accepted goal does not re-parse: " + back.error().message;
  if (!(*back == *g)) return std::string(how) + ": accepted goal changes through JSON";
  return "";
}

inline std::string completion_body(std::string_view content) {
  // A reply that is not valid UTF-8 cannot be JSON text: the content is sent as the server
  // would (bytes as they came), built by hand so nlohmann does not refuse to dump it.
  std::string escaped;
  escaped.reserve(content.size() + 16);
  for (char ch : content) {
    const auto c = static_cast<unsigned char>(ch);
    if (ch == '"' || ch == '\\') {
      escaped += '\\';
      escaped += ch;
    } else if (c < 0x20) {
      static const char* kHex = "0123456789abcdef";
      escaped += "\\u00";
      escaped += kHex[c >> 4];
      escaped += kHex[c & 0xF];
    } else {
      escaped += ch;
    }
  }
  return R"({"id":"fuzz","object":"chat.completion","choices":[{"index":0,"message":{"role":"assistant","content":")" +
         escaped + R"(","refusal":null},"finish_reason":"stop"}]})";
}

inline std::string plan_with_body(std::string body, const char* how) {
  LlmConfig config;
  config.base_url = "http://127.0.0.1:9";
  config.model = "fuzz-model";
  config.max_retries = 0;
  LlmPlanner planner(config, default_workspace(), std::make_unique<CannedHttp>(std::move(body)),
                     [](std::chrono::milliseconds) {});
  return check_goal(planner.plan(kFuzzInstruction), how);
}

inline std::string check_llm_reply(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    if (auto p = check_goal(goal_from_reply(text, kFuzzInstruction, default_workspace()), "goal_from_reply");
        !p.empty()) {
      return p;
    }
    if (auto p = plan_with_body(completion_body(text), "plan (content)"); !p.empty()) return p;
    if (auto p = plan_with_body(std::string(text), "plan (body)"); !p.empty()) return p;
  } catch (const std::exception& e) {
    return std::string("exception escaped: ") + e.what();
  } catch (...) {
    return "non-standard exception escaped";
  }
  return "";
}

}  // namespace grasp::planner::fuzz
