#pragma once
// The LLM client's only I/O: one blocking HTTP POST. Lifecycle: create once, post() from
// one thread at a time (not real-time safe: it blocks for up to the request timeout).

#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "grasp/proto/result.hpp"

namespace grasp::planner {

using Headers = std::vector<std::pair<std::string, std::string>>;

struct HttpRequest {
  std::string url;
  Headers headers;
  std::string body;
  std::chrono::milliseconds timeout{30000};  // whole request
  std::chrono::milliseconds connect_timeout{5000};
};

struct HttpResponse {
  long status = 0;
  Headers headers;  // names lowercased
  std::string body;
  [[nodiscard]] std::optional<std::string> header(std::string_view lowercase_name) const;
};

// Replies larger than this are refused (kTooLarge) so a misbehaving server cannot exhaust memory.
inline constexpr std::size_t kMaxResponseBytes = 4u << 20;

class HttpClient {
 public:
  virtual ~HttpClient() = default;
  // Transport failures are errors: kTimeout, kIo (connection refused, DNS, TLS), kTooLarge.
  // Any HTTP status, including 4xx/5xx, is a response.
  virtual Result<HttpResponse> post(const HttpRequest& request) = 0;
};

// libcurl (HTTP and HTTPS, system CA store, no redirects).
std::unique_ptr<HttpClient> make_curl_client();

}  // namespace grasp::planner
