#pragma once
// The LLM tests' scripted server and replies: a chat-completions server on 127.0.0.1 that
// answers as scripted, and the planner pointed at it with a recording sleeper.

#include <gtest/gtest.h>

#include <chrono>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "grasp/planner/llm_planner.hpp"
#include "grasp/planner/rule_compiler.hpp"
#include "grasp/planner/validate.hpp"
#include "test_http_server.hpp"

namespace grasp::planner::llm_testing {

using nlohmann::json;
using testing::ScriptedReply;
using testing::TestHttpServer;

// A valid model answer: the embedded compiler's goal for the paper's example, as JSON text.
inline std::string valid_goal_text() {
  auto g =
      compile_instruction("Place all the blue objects on the top shelf and the metal things on the bottom two shelves",
                          default_workspace());
  EXPECT_TRUE(g.ok());
  return to_json(*g).dump();
}

inline std::string completion(const json& message) {
  return json{{"id", "chatcmpl-test"},
              {"object", "chat.completion"},
              {"choices", json::array({json{{"index", 0}, {"message", message}, {"finish_reason", "stop"}}})}}
      .dump();
}

inline ScriptedReply ok_content(const std::string& content) {
  ScriptedReply r;
  r.body = completion(json{{"role", "assistant"}, {"content", content}, {"refusal", nullptr}});
  return r;
}

inline ScriptedReply status(int code, std::vector<std::pair<std::string, std::string>> headers = {}) {
  ScriptedReply r;
  r.status = code;
  r.headers = std::move(headers);
  r.body = R"({"error":{"message":"scripted failure"}})";
  return r;
}

struct Harness {
  TestHttpServer server;
  std::vector<std::chrono::milliseconds> slept;
  LlmConfig config;
  Harness() {
    config.base_url = server.base_url();
    config.model = "test-model";
    config.api_key = "sk-test-123";
    config.timeout_ms = 2000;
    config.max_retries = 2;
  }
  LlmPlanner planner() {
    return LlmPlanner(config, default_workspace(), make_curl_client(),
                      [this](std::chrono::milliseconds d) { slept.push_back(d); });
  }
};

inline constexpr const char* kInstruction =
    "Place all the blue objects on the top shelf and the metal things on the bottom two shelves";

}  // namespace grasp::planner::llm_testing
