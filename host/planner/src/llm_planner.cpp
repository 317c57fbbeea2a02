#include "grasp/planner/llm_planner.hpp"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <string_view>
#include <thread>

#include "grasp/planner/validate.hpp"
#include "grasp/planner/workspace.hpp"
#include "grasp/session/json_reader.hpp"

namespace grasp::planner {
namespace {

using nlohmann::json;

std::string fixed3(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f", v);
  return buf;
}

std::string excerpt(const std::string& s, std::size_t n = 200) {
  const std::string head = utf8_excerpt(s, n);
  return s.size() <= n ? head : head + "...";
}

// The host of an http(s) URL: "http://user@[::1]:8080/v1" -> "::1".
std::string url_host(std::string_view url) {
  const auto scheme = url.find("://");
  if (scheme != std::string_view::npos) url.remove_prefix(scheme + 3);
  url = url.substr(0, url.find_first_of("/?#"));
  if (const auto at = url.rfind('@'); at != std::string_view::npos) url.remove_prefix(at + 1);
  if (url.starts_with('[')) return std::string(url.substr(1, url.find(']') - 1));
  return std::string(url.substr(0, url.find(':')));
}

// Retry-After is either delta-seconds or an HTTP date; only the former is worth honouring here.
std::optional<std::chrono::milliseconds> retry_after(const HttpResponse& r) {
  auto h = r.header("retry-after");
  if (!h || h->empty() || h->size() > 6 ||
      !std::all_of(h->begin(), h->end(), [](char c) { return c >= '0' && c <= '9'; })) {
    return std::nullopt;
  }
  return std::chrono::milliseconds(std::stoll(*h) * 1000);
}

}  // namespace

Result<LlmConfig> llm_config_from_json(const nlohmann::json& j) {
  LlmConfig c;
  session::JsonSection s(j, "llm",
                         {"base_url", "model", "api_key", "timeout_ms", "connect_timeout_ms", "max_retries",
                          "backoff_initial_ms", "backoff_max_ms", "temperature", "schema_name"});
  constexpr std::size_t kMaxText = 4096;
  s.string("base_url", kMaxText, c.base_url, session::Empty::kRejected)
      .string("model", kMaxText, c.model, session::Empty::kRejected)
      .string("api_key", kMaxText, c.api_key)
      .string("schema_name", kMaxText, c.schema_name, session::Empty::kRejected)
      .integer("timeout_ms", 1, 600000, c.timeout_ms)
      .integer("connect_timeout_ms", 1, 60000, c.connect_timeout_ms)
      .integer("max_retries", 0, 10, c.max_retries)
      .integer("backoff_initial_ms", 0, 60000, c.backoff_initial_ms)
      .integer("backoff_max_ms", 0, 600000, c.backoff_max_ms)
      .number("temperature", 0.0, 2.0, c.temperature);
  if (s.ok() && !c.base_url.starts_with("http://") && !c.base_url.starts_with("https://"))
    s.fail("base_url", "must start with http:// or https://, got \"" + c.base_url + "\"");
  if (auto st = s.status(); !st) return st.error();
  return c;
}

void apply_env(LlmConfig& config, const GetEnv& getenv) {
  auto set = [&](const char* name, std::string& field) {
    const char* v = getenv(name);
    if (v && *v) field = v;
  };
  set("GRASP_LLM_URL", config.base_url);
  set("GRASP_LLM_MODEL", config.model);
  set("OPENAI_API_KEY", config.api_key);
}

bool is_loopback_host(std::string_view host) {
  std::string h(host);
  for (auto& ch : h) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  if (h == "localhost" || h.ends_with(".localhost") || h == "::1") return true;
  // 127.0.0.0/8 as a dotted quad: "127.0.0.1", not "127.0.0.1.example.com".
  if (!h.starts_with("127.") || std::count(h.begin(), h.end(), '.') != 3) return false;
  return std::all_of(h.begin(), h.end(), [](char ch) { return ch == '.' || (ch >= '0' && ch <= '9'); });
}

Status check_key_transport(const LlmConfig& c) {
  if (c.api_key.empty() || !c.base_url.starts_with("http://")) return {};
  const std::string host = url_host(c.base_url);
  if (is_loopback_host(host)) return {};
  return make_error(ErrorCode::kInvalidArgument, "refusing to send the API key in clear text to " + host +
                                                     " over http://: use https:// or a loopback server");
}

std::string chat_completions_url(const std::string& base_url) {
  std::string base = base_url;
  while (!base.empty() && base.back() == '/') base.pop_back();
  if (base.ends_with("/v1/chat/completions")) return base;
  if (base.ends_with("/v1")) return base + "/chat/completions";
  return base + "/v1/chat/completions";
}

std::string system_prompt(const WorkspaceLayout& l) {
  std::string s;
  s += "You turn a person's instruction for a shelf-sorting robot into a goal state (JSON).\n\n";
  s += "WORKSPACE. Coordinates are normalized to the shelf camera image: x from 0 (left) to 1 (right), "
       "y from 0 (top) to 1 (bottom). The shelf unit spans x [" +
       fixed3(l.x_min) + ", " + fixed3(l.x_max) + "]. Shelves, top to bottom:\n";
  for (const auto& sh : l.shelves)
    s += "- " + sh.name + " shelf: y [" + fixed3(sh.y_min) + ", " + fixed3(sh.y_max) + "]\n";
  const Span left = column_span(l, Column::kLeft);
  const Span centre = column_span(l, Column::kCentre);
  const Span right = column_span(l, Column::kRight);
  s += "Columns: left x [" + fixed3(left.lo) + ", " + fixed3(left.hi) + "], centre x [" + fixed3(centre.lo) + ", " +
       fixed3(centre.hi) + "], right x [" + fixed3(right.lo) + ", " + fixed3(right.hi) + "].";
  s += l.exact_halves ? " Left and right are exact halves.\n" : " Left and right exclude the central column.\n";
  s += "\nOUTPUT. Reply with one JSON object following the schema: \"instruction\" (copy the user's text), "
       "\"workspace\" (copy the layout above; it is replaced by ours anyway) and \"groups\". Each group is one set of "
       "objects:\n"
       "- \"query\": a short detector phrase in plural English, e.g. \"blue objects\", \"metal things\", "
       "\"small red plastic cups\". One phrase per group; never join phrases with \".\" or \"or\". "
       "\"red and blue cups\" are two groups.\n"
       "- \"attributes\": the words of the query by kind (colours, materials, shapes, sizes, categories), singular, "
       "lowercase.\n"
       "- \"exclude\": queries of objects that must NOT be in this group (\"everything else\" excludes the other "
       "groups' queries; "
       "\"cups except the red ones\" excludes \"red cups\"); usually empty.\n"
       "- \"region\": \"name\" (the place in words), \"boxes\" (list of [cx, cy, w, h], centre format, normalized) and "
       "\"bounds\" (x_min, x_max, y_min, y_max: the rectangle an object's centre must be in).\n";
  s += "\nSPATIAL WORDS -> BOXES.\n"
       "- A shelf is its band in y over the column's x range. \"top two shelves\" / \"bottom two shelves\" give one "
       "box per shelf; "
       "the bounds cover all of them.\n"
       "- \"left\"/\"right\" use the left/right column, \"centre\"/\"middle of the shelf\" the centre column, "
       "\"left half\"/\"right half\" exact halves.\n"
       "- A corner (\"top left\") is the left or right column of the top or bottom shelf.\n"
       "- Inset every box by " +
       fixed3(l.margin) +
       " on each side inside its cell; bounds are the cells without inset.\n"
       "- Every box must lie inside the shelf unit and its centre inside the group's bounds.\n"
       "- If the instruction cannot be turned into groups and places, refuse instead of guessing.\n";
  return s;
}

nlohmann::json build_request(const LlmConfig& c, const nlohmann::json& messages) {
  return json{{"model", c.model},
              {"messages", messages},
              {"temperature", c.temperature},
              {"response_format",
               {{"type", "json_schema"},
                {"json_schema", {{"name", c.schema_name}, {"strict", true}, {"schema", goal_schema()}}}}}};
}

LlmPlanner::LlmPlanner(LlmConfig config, WorkspaceLayout layout, std::unique_ptr<HttpClient> http, Sleeper sleeper)
    : config_(std::move(config)), layout_(std::move(layout)), http_(std::move(http)), sleeper_(std::move(sleeper)) {
  if (!sleeper_) sleeper_ = [](std::chrono::milliseconds d) { std::this_thread::sleep_for(d); };
}

Result<nlohmann::json> LlmPlanner::send(const nlohmann::json& messages) {
  if (auto st = check_key_transport(config_); !st.ok()) return st.error();
  HttpRequest req;
  req.url = chat_completions_url(config_.base_url);
  req.headers = {{"Content-Type", "application/json"}, {"Accept", "application/json"}};
  if (!config_.api_key.empty()) req.headers.emplace_back("Authorization", "Bearer " + config_.api_key);
  // Replace, not throw on, invalid UTF-8: a model's text is echoed back in the repair round.
  req.body = build_request(config_, messages).dump(-1, ' ', false, json::error_handler_t::replace);
  req.timeout = std::chrono::milliseconds(config_.timeout_ms);
  req.connect_timeout = std::chrono::milliseconds(config_.connect_timeout_ms);
  std::chrono::milliseconds backoff(config_.backoff_initial_ms);
  const std::chrono::milliseconds cap(config_.backoff_max_ms);
  for (int attempt = 0;; ++attempt) {
    ++stats_.http_requests;
    auto resp = http_->post(req);
    if (!resp.ok()) return resp.error();
    const long status = resp->status;
    if (status == 429 || status >= 500) {
      if (attempt >= config_.max_retries) {
        return make_error(ErrorCode::kIo, "LLM server " + req.url + " returned HTTP " + std::to_string(status) +
                                              " after " + std::to_string(attempt + 1) +
                                              " attempts: " + excerpt(resp->body));
      }
      auto wait = retry_after(*resp).value_or(backoff);
      wait = std::min(wait, cap);
      stats_.sleeps.push_back(wait);
      ++stats_.retries;
      sleeper_(wait);
      backoff = std::min(backoff * 2, cap);
      continue;
    }
    if (status < 200 || status >= 300) {
      return make_error(ErrorCode::kIo, "LLM server " + req.url + " returned HTTP " + std::to_string(status) + ": " +
                                            excerpt(resp->body));
    }
    if (const auto depth = json_nesting_depth(resp->body); depth > kMaxReplyDepth) {
      return make_error(ErrorCode::kTooLarge, "LLM server reply nests " + std::to_string(depth) + " deep: at most " +
                                                  std::to_string(kMaxReplyDepth));
    }
    json body = json::parse(resp->body, nullptr, /*allow_exceptions=*/false);
    if (body.is_discarded() || !body.is_object()) {
      return make_error(ErrorCode::kBadJson, "LLM server reply is not a JSON object: " + excerpt(resp->body));
    }
    return body;
  }
}

Result<GoalState> LlmPlanner::plan(std::string_view instruction) {
  if (instruction.empty()) return make_error(ErrorCode::kInvalidArgument, "instruction: must not be empty");
  if (instruction.size() > kMaxInstructionChars) {
    return make_error(ErrorCode::kInvalidArgument,
                      "instruction: must be at most " + std::to_string(kMaxInstructionChars) + " characters");
  }
  json messages = json::array({json{{"role", "system"}, {"content", system_prompt(layout_)}},
                               json{{"role", "user"}, {"content", std::string(instruction)}}});
  for (int round = 0;; ++round) {
    auto body = send(messages);
    if (!body.ok()) return body.error();
    const json& b = *body;
    if (!b.contains("choices") || !b["choices"].is_array() || b["choices"].empty() || !b["choices"][0].is_object() ||
        !b["choices"][0].contains("message") || !b["choices"][0]["message"].is_object()) {
      return make_error(ErrorCode::kBadJson, "LLM reply has no choices[0].message: " + excerpt(b.dump()));
    }
    const json& msg = b["choices"][0]["message"];
    if (msg.contains("refusal") && msg["refusal"].is_string() && !msg["refusal"].get<std::string>().empty()) {
      return make_error(ErrorCode::kUnsupported, "the LLM refused: " + excerpt(msg["refusal"].get<std::string>()));
    }
    if (!msg.contains("content") || !msg["content"].is_string()) {
      return make_error(ErrorCode::kBadJson, "LLM reply has no text in choices[0].message.content");
    }
    const std::string content = msg["content"].get<std::string>();
    auto goal = goal_from_reply(content, instruction, layout_);
    if (goal.ok()) return goal;
    if (round >= 1) {
      return make_error(ErrorCode::kInvalidArgument,
                        "LLM reply still invalid after one repair attempt: " + goal.error().message);
    }
    ++stats_.repairs;
    messages.push_back(json{{"role", "assistant"}, {"content", content}});
    messages.push_back(json{{"role", "user"},
                            {"content", "That reply is invalid: " + goal.error().message +
                                            ". Reply again with the corrected goal state JSON only."}});
  }
}

}  // namespace grasp::planner
