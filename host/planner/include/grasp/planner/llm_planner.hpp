#pragma once
// The LLM planner: an OpenAI-compatible chat-completions client that asks for a goal state
// under the strict JSON Schema, validates the reply and allows one repair round.
//
//   POST {base_url}/v1/chat/completions
//   {"model", "messages":[system, user], "temperature":0,
//    "response_format":{"type":"json_schema","json_schema":{"name","strict":true,"schema"}}}
//
// The nested response_format is the form OpenAI, llama.cpp's server, vLLM and Ollama's
// OpenAI endpoint all read. Lifecycle: construct, plan() any number of times from one thread.

#include <chrono>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "grasp/planner/http.hpp"
#include "grasp/proto/goal.hpp"

namespace grasp::planner {

struct LlmConfig {
  std::string base_url = "https://api.openai.com";  // "/v1/chat/completions" is appended
  std::string model = "gpt-4o-mini";
  std::string api_key;     // sent as "Authorization: Bearer ..." if set
  int timeout_ms = 60000;  // whole request
  int connect_timeout_ms = 5000;
  int max_retries = 3;           // extra attempts after 429 / 5xx
  int backoff_initial_ms = 500;  // doubled per retry
  int backoff_max_ms = 8000;     // also caps Retry-After
  double temperature = 0.0;
  std::string schema_name = "goal_state";
};

// Config keys are the field names above; errors name the key and its range
// ("llm.timeout_ms: must be in [1, 600000], got 0").
Result<LlmConfig> llm_config_from_json(const nlohmann::json& j);

// GRASP_LLM_URL, GRASP_LLM_MODEL and OPENAI_API_KEY override the config when set and non-empty.
using GetEnv = std::function<const char*(const char*)>;
void apply_env(LlmConfig& config, const GetEnv& getenv);

std::string chat_completions_url(const std::string& base_url);

// "localhost", "*.localhost", 127.0.0.0/8 and ::1.
bool is_loopback_host(std::string_view host);

// An API key goes over https://, or over http:// only to a loopback server (llama.cpp,
// Ollama on this machine); anything else is refused, naming the host. plan() checks it too.
Status check_key_transport(const LlmConfig& config);

// The system prompt: the workspace (shelf bands, columns, margins), the output format and
// the rules for turning spatial words into boxes.
std::string system_prompt(const WorkspaceLayout& layout);

// The request body for the given conversation.
nlohmann::json build_request(const LlmConfig& config, const nlohmann::json& messages);

// Injected so tests do not sleep for real; the default calls std::this_thread::sleep_for.
using Sleeper = std::function<void(std::chrono::milliseconds)>;

struct LlmStats {
  int http_requests = 0;
  int retries = 0;  // 429 / 5xx retries
  int repairs = 0;  // invalid replies shown back to the model
  std::vector<std::chrono::milliseconds> sleeps;
};

class LlmPlanner {
 public:
  LlmPlanner(LlmConfig config, WorkspaceLayout layout, std::unique_ptr<HttpClient> http, Sleeper sleeper = {});

  // Errors: kTimeout / kIo (transport), kUnsupported (the model refused),
  // kInvalidArgument (reply still invalid after the repair round, or an API key that would
  // go over plain http:// to another host), kIo (HTTP errors), kTooLarge (a reply nested
  // deeper than kMaxReplyDepth or longer than kMaxReplyContentBytes).
  Result<GoalState> plan(std::string_view instruction);

  [[nodiscard]] const LlmStats& stats() const noexcept { return stats_; }

 private:
  Result<nlohmann::json> send(const nlohmann::json& messages);

  LlmConfig config_;
  WorkspaceLayout layout_;
  std::unique_ptr<HttpClient> http_;
  Sleeper sleeper_;
  LlmStats stats_;
};

}  // namespace grasp::planner
