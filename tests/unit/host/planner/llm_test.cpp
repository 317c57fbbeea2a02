// The LLM client against a scripted chat-completions server on 127.0.0.1.
#include <gtest/gtest.h>

#include <chrono>
#include <nlohmann/json.hpp>

#include "grasp/planner/llm_planner.hpp"
#include "grasp/planner/planner.hpp"
#include "grasp/planner/rule_compiler.hpp"
#include "grasp/planner/validate.hpp"
#include "llm_harness.hpp"

namespace grasp::planner {
namespace {

using nlohmann::json;
using namespace llm_testing;

TEST(LlmPlanner, SendsModelMessagesStrictSchemaAndAuthHeader) {
  Harness h;
  h.server.script(ok_content(valid_goal_text()));
  auto p = h.planner();
  ASSERT_TRUE(p.plan(kInstruction).ok());
  const auto reqs = h.server.requests();
  ASSERT_EQ(reqs.size(), 1u);
  EXPECT_EQ(reqs[0].method, "POST");
  EXPECT_EQ(reqs[0].target, "/v1/chat/completions");
  EXPECT_EQ(reqs[0].header("authorization"), "Bearer sk-test-123");
  EXPECT_EQ(reqs[0].header("content-type"), "application/json");
  const json body = json::parse(reqs[0].body);
  EXPECT_EQ(body["model"], "test-model");
  ASSERT_EQ(body["messages"].size(), 2u);
  EXPECT_EQ(body["messages"][0]["role"], "system");
  EXPECT_NE(body["messages"][0]["content"].get<std::string>().find("top shelf: y [0.000, 0.333]"), std::string::npos);
  EXPECT_EQ(body["messages"][1]["role"], "user");
  EXPECT_EQ(body["messages"][1]["content"], kInstruction);
  // The nested form llama.cpp also reads; the flat form would be silently unconstrained there.
  EXPECT_EQ(body["response_format"]["type"], "json_schema");
  EXPECT_EQ(body["response_format"]["json_schema"]["name"], "goal_state");
  EXPECT_EQ(body["response_format"]["json_schema"]["strict"], true);
  EXPECT_EQ(body["response_format"]["json_schema"]["schema"], goal_schema());
  EXPECT_FALSE(body["response_format"].contains("schema"));
}

TEST(LlmPlanner, OmitsAuthHeaderWithoutKey) {
  Harness h;
  h.config.api_key.clear();
  h.server.script(ok_content(valid_goal_text()));
  auto p = h.planner();
  ASSERT_TRUE(p.plan(kInstruction).ok());
  EXPECT_EQ(h.server.requests().at(0).header("authorization"), "");
}

TEST(LlmPlanner, AcceptsValidReplyAndKeepsOurInstructionAndWorkspace) {
  Harness h;
  json reply = json::parse(valid_goal_text());
  reply["instruction"] = "something the model paraphrased";
  reply["workspace"]["shelves"][0]["y_max"] = 0.3;  // the model's echo is not trusted
  h.server.script(ok_content(reply.dump()));
  auto p = h.planner();
  auto g = p.plan(kInstruction);
  ASSERT_TRUE(g.ok()) << g.error().describe();
  ASSERT_EQ(g->groups.size(), 2u);
  EXPECT_EQ(g->groups[0].query, "blue objects");
  EXPECT_EQ(g->groups[1].query, "metal things");
  EXPECT_EQ(g->instruction, kInstruction);
  EXPECT_EQ(g->workspace, default_workspace());
  EXPECT_EQ(p.stats().repairs, 0);
}

TEST(LlmPlanner, RepairsNonJsonContentOnceShowingTheError) {
  Harness h;
  h.server.script(ok_content("Sure! Here is your goal state: blue on top."));
  h.server.script(ok_content(valid_goal_text()));
  auto p = h.planner();
  auto g = p.plan(kInstruction);
  ASSERT_TRUE(g.ok()) << g.error().describe();
  EXPECT_EQ(p.stats().repairs, 1);
  const auto reqs = h.server.requests();
  ASSERT_EQ(reqs.size(), 2u);
  const json second = json::parse(reqs[1].body);
  ASSERT_EQ(second["messages"].size(), 4u);
  EXPECT_EQ(second["messages"][2]["role"], "assistant");
  EXPECT_EQ(second["messages"][2]["content"], "Sure! Here is your goal state: blue on top.");
  EXPECT_NE(second["messages"][3]["content"].get<std::string>().find("reply is not JSON"), std::string::npos);
}

TEST(LlmPlanner, GivesUpAfterOneRepairWithTheValidationError) {
  Harness h;
  h.server.script(ok_content("not json"));
  h.server.script(ok_content("still not json"));
  h.server.script(ok_content(valid_goal_text()));  // never requested
  auto p = h.planner();
  auto g = p.plan(kInstruction);
  ASSERT_FALSE(g.ok());
  EXPECT_EQ(g.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(g.error().message.find("after one repair attempt"), std::string::npos);
  EXPECT_NE(g.error().message.find("still not json"), std::string::npos);
  EXPECT_EQ(h.server.requests().size(), 2u);
}

TEST(LlmPlanner, RejectsSchemaViolatingJsonNamingTheField) {
  Harness h;
  json bad = json::parse(valid_goal_text());
  bad["groups"][0]["colour"] = "blue";  // not in the schema
  h.server.script(ok_content(bad.dump()));
  h.server.script(ok_content(bad.dump()));
  auto p = h.planner();
  auto g = p.plan(kInstruction);
  ASSERT_FALSE(g.ok());
  EXPECT_NE(g.error().message.find("groups[0].colour: unknown field"), std::string::npos) << g.error().message;
  const json second = json::parse(h.server.requests().at(1).body);
  EXPECT_NE(second["messages"][3]["content"].get<std::string>().find("groups[0].colour"), std::string::npos);
}

TEST(LlmPlanner, RejectsWrongTypeAgainstSchema) {
  Harness h;
  json bad = json::parse(valid_goal_text());
  bad["groups"][1]["query"] = 42;
  h.server.script(ok_content(bad.dump()));
  h.server.script(ok_content(bad.dump()));
  auto p = h.planner();
  auto g = p.plan(kInstruction);
  ASSERT_FALSE(g.ok());
  EXPECT_NE(g.error().message.find("groups[1].query: must be of type \"string\""), std::string::npos)
      << g.error().message;
}

TEST(LlmPlanner, RejectsOutOfRangeBoxesThenAcceptsRepair) {
  Harness h;
  json bad = json::parse(valid_goal_text());
  bad["groups"][0]["region"]["boxes"][0] = json::array({0.5, 0.1, 0.2, -0.3});
  h.server.script(ok_content(bad.dump()));
  h.server.script(ok_content(valid_goal_text()));
  auto p = h.planner();
  auto g = p.plan(kInstruction);
  ASSERT_TRUE(g.ok()) << g.error().describe();
  const json second = json::parse(h.server.requests().at(1).body);
  EXPECT_NE(second["messages"][3]["content"].get<std::string>().find("groups[0].region.boxes[0][3]: must be in [0,1]"),
            std::string::npos)
      << second["messages"][3]["content"];
}

TEST(LlmPlanner, RejectsBoxOutsideTheShelfUnit) {
  Harness h;
  WorkspaceLayout narrow = default_workspace();
  narrow.x_min = 0.2;
  narrow.x_max = 0.8;
  json bad = json::parse(valid_goal_text());  // full-width boxes: outside the narrower unit
  h.server.script(ok_content(bad.dump()));
  h.server.script(ok_content(bad.dump()));
  LlmPlanner p(h.config, narrow, make_curl_client(), [](std::chrono::milliseconds) {});
  auto g = p.plan(kInstruction);
  ASSERT_FALSE(g.ok());
  EXPECT_NE(g.error().message.find("outside the shelf unit"), std::string::npos) << g.error().message;
}

TEST(LlmPlanner, NormalizesPixelCoordinateBoxes) {
  Harness h;
  // A model answering in pixels of a 640x480 image.
  json reply = json::parse(valid_goal_text());
  reply["groups"][0]["region"]["boxes"] = json::array({json::array({320, 80, 640, 160})});
  reply["groups"][0]["region"]["bounds"] = json{{"x_min", 0}, {"x_max", 640}, {"y_min", 0}, {"y_max", 160}};
  reply["groups"][1]["region"]["boxes"] = json::array({json::array({320, 320, 640, 320})});
  reply["groups"][1]["region"]["bounds"] = json{{"x_min", 0}, {"x_max", 640}, {"y_min", 160}, {"y_max", 480}};
  h.server.script(ok_content(reply.dump()));
  auto p = h.planner();
  auto g = p.plan(kInstruction);
  ASSERT_TRUE(g.ok()) << g.error().describe();
  EXPECT_DOUBLE_EQ(g->groups[0].region.boxes[0].cx, 0.5);
  EXPECT_DOUBLE_EQ(g->groups[0].region.boxes[0].h, 160.0 / 480.0);
  EXPECT_DOUBLE_EQ(g->groups[1].region.boxes[0].cy, 320.0 / 480.0);
  EXPECT_DOUBLE_EQ(g->groups[1].region.bounds.y_min, 1.0 / 3.0);
  EXPECT_EQ(p.stats().repairs, 0);
}

TEST(LlmPlanner, ReportsRefusalWithoutRepair) {
  Harness h;
  ScriptedReply r;
  r.body = completion(json{{"role", "assistant"}, {"content", nullptr}, {"refusal", "I can't help with that."}});
  h.server.script(r);
  auto p = h.planner();
  auto g = p.plan("do something dangerous");
  ASSERT_FALSE(g.ok());
  EXPECT_EQ(g.error().code, ErrorCode::kUnsupported);
  EXPECT_NE(g.error().message.find("I can't help with that."), std::string::npos);
  EXPECT_EQ(h.server.requests().size(), 1u);
}

TEST(LlmPlanner, RetriesAfter429HonouringRetryAfter) {
  Harness h;
  h.server.script(status(429, {{"Retry-After", "2"}}));
  h.server.script(ok_content(valid_goal_text()));
  auto p = h.planner();
  auto g = p.plan(kInstruction);
  ASSERT_TRUE(g.ok()) << g.error().describe();
  ASSERT_EQ(h.slept.size(), 1u);
  EXPECT_EQ(h.slept[0], std::chrono::milliseconds(2000));
  EXPECT_EQ(p.stats().retries, 1);
  EXPECT_EQ(h.server.requests().size(), 2u);
}

TEST(LlmPlanner, BacksOffExponentiallyOn5xxThenFails) {
  Harness h;
  h.config.backoff_initial_ms = 100;
  h.config.backoff_max_ms = 1000;
  for (int i = 0; i < 3; ++i) h.server.script(status(500));
  auto p = h.planner();
  auto g = p.plan(kInstruction);
  ASSERT_FALSE(g.ok());
  EXPECT_EQ(g.error().code, ErrorCode::kIo);
  EXPECT_NE(g.error().message.find("HTTP 500 after 3 attempts"), std::string::npos) << g.error().message;
  ASSERT_EQ(h.slept.size(), 2u);
  EXPECT_EQ(h.slept[0], std::chrono::milliseconds(100));
  EXPECT_EQ(h.slept[1], std::chrono::milliseconds(200));
  EXPECT_EQ(h.server.requests().size(), 3u);
}

TEST(LlmPlanner, CapsRetryAfterAtBackoffMax) {
  Harness h;
  h.config.backoff_max_ms = 1500;
  h.server.script(status(503, {{"Retry-After", "120"}}));
  h.server.script(ok_content(valid_goal_text()));
  auto p = h.planner();
  ASSERT_TRUE(p.plan(kInstruction).ok());
  ASSERT_EQ(h.slept.size(), 1u);
  EXPECT_EQ(h.slept[0], std::chrono::milliseconds(1500));
}

TEST(LlmPlanner, DoesNotRetryClientErrors) {
  Harness h;
  h.server.script(status(401));
  auto p = h.planner();
  auto g = p.plan(kInstruction);
  ASSERT_FALSE(g.ok());
  EXPECT_NE(g.error().message.find("HTTP 401"), std::string::npos);
  EXPECT_TRUE(h.slept.empty());
  EXPECT_EQ(h.server.requests().size(), 1u);
}

TEST(LlmPlanner, TimesOutWhenServerNeverAnswers) {
  Harness h;
  h.config.timeout_ms = 200;
  ScriptedReply hang;
  hang.kind = ScriptedReply::Kind::kHang;
  h.server.script(hang);
  auto p = h.planner();
  const auto t0 = std::chrono::steady_clock::now();
  auto g = p.plan(kInstruction);
  const auto elapsed = std::chrono::steady_clock::now() - t0;
  ASSERT_FALSE(g.ok());
  EXPECT_EQ(g.error().code, ErrorCode::kTimeout);
  EXPECT_NE(g.error().message.find("200 ms"), std::string::npos);
  EXPECT_LT(elapsed, std::chrono::seconds(5));
}

TEST(LlmPlanner, ReportsConnectionRefused) {
  LlmConfig c;
  c.base_url = "http://127.0.0.1:" + std::to_string(testing::unused_port());
  c.timeout_ms = 1000;
  LlmPlanner p(c, default_workspace(), make_curl_client(), [](std::chrono::milliseconds) {});
  auto g = p.plan(kInstruction);
  ASSERT_FALSE(g.ok());
  EXPECT_EQ(g.error().code, ErrorCode::kIo);
  EXPECT_NE(g.error().message.find("127.0.0.1"), std::string::npos) << g.error().message;
}

TEST(LlmPlanner, RejectsReplyWithoutChoices) {
  Harness h;
  ScriptedReply r;
  r.body = R"({"object":"chat.completion","choices":[]})";
  h.server.script(r);
  auto p = h.planner();
  auto g = p.plan(kInstruction);
  ASSERT_FALSE(g.ok());
  EXPECT_EQ(g.error().code, ErrorCode::kBadJson);
}

TEST(Plan, FallsBackToRulesWhenLlmFails) {
  Harness h;
  h.server.script(status(400));
  auto p = h.planner();
  PlannerConfig config;
  auto out = plan(kInstruction, config, PlannerKind::kLlm, /*fallback_to_rules=*/true, &p);
  ASSERT_TRUE(out.ok()) << out.error().describe();
  EXPECT_EQ(out->used, PlannerKind::kRules);
  ASSERT_TRUE(out->llm_error.has_value());
  EXPECT_NE(out->llm_error->message.find("HTTP 400"), std::string::npos);
  EXPECT_EQ(out->goal.groups.size(), 2u);
}

TEST(Plan, ReportsLlmErrorWithoutFallback) {
  Harness h;
  h.server.script(status(400));
  auto p = h.planner();
  auto out = plan(kInstruction, PlannerConfig{}, PlannerKind::kLlm, /*fallback_to_rules=*/false, &p);
  ASSERT_FALSE(out.ok());
  EXPECT_NE(out.error().message.find("HTTP 400"), std::string::npos);
}

TEST(LlmConfig, EnvironmentOverridesConfig) {
  LlmConfig c;
  c.base_url = "http://from-config:8080";
  c.model = "config-model";
  apply_env(c, [](const char* name) -> const char* {
    if (std::string(name) == "GRASP_LLM_URL") return "http://127.0.0.1:11434";
    if (std::string(name) == "OPENAI_API_KEY") return "sk-env";
    if (std::string(name) == "GRASP_LLM_MODEL") return "";  // empty: ignored
    return nullptr;
  });
  EXPECT_EQ(c.base_url, "http://127.0.0.1:11434");
  EXPECT_EQ(c.api_key, "sk-env");
  EXPECT_EQ(c.model, "config-model");
}

TEST(LlmConfig, ParsesKeysAndNamesBadOnes) {
  auto c = llm_config_from_json(json{{"base_url", "http://localhost:8080"}, {"model", "llama"}, {"timeout_ms", 1500}});
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(c->timeout_ms, 1500);
  EXPECT_EQ(c->model, "llama");
  auto bad = llm_config_from_json(json{{"timeout_ms", 0}});
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().message, "llm.timeout_ms: must be in [1, 600000], got 0");
  auto unknown = llm_config_from_json(json{{"modle", "x"}});
  ASSERT_FALSE(unknown.ok());
  EXPECT_EQ(unknown.error().message,
            "llm.modle: unknown key (allowed: base_url, model, api_key, timeout_ms, connect_timeout_ms, max_retries, "
            "backoff_initial_ms, backoff_max_ms, temperature, schema_name)");
  auto scheme = llm_config_from_json(json{{"base_url", "ftp://x"}});
  ASSERT_FALSE(scheme.ok());
  EXPECT_EQ(scheme.error().message, "llm.base_url: must start with http:// or https://, got \"ftp://x\"");
  auto hot = llm_config_from_json(json{{"temperature", 2.5}});
  ASSERT_FALSE(hot.ok());
  EXPECT_EQ(hot.error().message, "llm.temperature: must be in [0, 2], got 2.5");
  auto empty = llm_config_from_json(json{{"model", ""}});
  ASSERT_FALSE(empty.ok());
  EXPECT_EQ(empty.error().message, "llm.model: must not be empty");
}

TEST(LlmConfig, BuildsChatCompletionsUrl) {
  EXPECT_EQ(chat_completions_url("https://api.openai.com"), "https://api.openai.com/v1/chat/completions");
  EXPECT_EQ(chat_completions_url("http://localhost:8080/"), "http://localhost:8080/v1/chat/completions");
  EXPECT_EQ(chat_completions_url("http://localhost:11434/v1"), "http://localhost:11434/v1/chat/completions");
}

}  // namespace
}  // namespace grasp::planner
