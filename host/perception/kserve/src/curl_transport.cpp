// The libcurl connection: one easy handle per detector, so the TCP (and TLS) connection is kept
// alive from frame to frame.
#include <curl/curl.h>

#include <algorithm>
#include <cctype>
#include <mutex>

#include "grasp/kserve/kserve_detector.hpp"

namespace grasp::kserve {
namespace {

using perception::kserve::Failure;
using perception::kserve::make_failure;

// A reply holds at most a batch of logits; anything past this is a misbehaving server.
constexpr std::size_t kMaxReplyBytes = 256u << 20;

struct Sink {
  std::string body;
  std::optional<std::size_t> header_length;
  bool overflow = false;
};

size_t on_body(char* data, size_t size, size_t count, void* user) {
  auto* sink = static_cast<Sink*>(user);
  const size_t n = size * count;
  if (sink->body.size() + n > kMaxReplyBytes) {
    sink->overflow = true;
    return 0;
  }
  sink->body.append(data, n);
  return n;
}

size_t on_header(char* data, size_t size, size_t count, void* user) {
  auto* sink = static_cast<Sink*>(user);
  const size_t n = size * count;
  std::string line(data, n);
  if (line.starts_with("HTTP/")) sink->header_length.reset();
  std::string lower = line;
  std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return std::tolower(c); });
  constexpr std::string_view kKey = "inference-header-content-length:";
  if (lower.starts_with(kKey)) {
    std::size_t v = 0;
    bool any = false;
    for (std::size_t i = kKey.size(); i < line.size(); ++i) {
      const char c = line[i];
      if (c >= '0' && c <= '9') {
        v = v * 10 + static_cast<std::size_t>(c - '0');
        any = true;
      } else if (any) {
        break;
      }
    }
    if (any) sink->header_length = v;
  }
  return n;
}

class CurlTransport final : public Transport {
 public:
  explicit CurlTransport(TransportConfig c) : config_(std::move(c)) {
    static std::once_flag once;
    std::call_once(once, [] { curl_global_init(CURL_GLOBAL_DEFAULT); });
    handle_ = curl_easy_init();
  }
  ~CurlTransport() override {
    if (handle_) curl_easy_cleanup(handle_);
  }
  CurlTransport(const CurlTransport&) = delete;
  CurlTransport& operator=(const CurlTransport&) = delete;

  Result<HttpReply> get(const std::string& path) override { return perform("GET", path, nullptr, 0); }
  Result<HttpReply> post(const std::string& path, const std::string& body, std::size_t header_length) override {
    return perform("POST", path, &body, header_length);
  }

 private:
  Result<HttpReply> perform(const char* method, const std::string& path, const std::string* body,
                            std::size_t header_length) {
    if (!handle_) return make_error(ErrorCode::kInternal, "libcurl: curl_easy_init failed");
    CURL* h = handle_;
    curl_easy_reset(h);
    Sink sink;
    curl_slist* hdrs = nullptr;
    if (!config_.token.empty()) hdrs = curl_slist_append(hdrs, ("Authorization: Bearer " + config_.token).c_str());
    hdrs = curl_slist_append(hdrs, "Expect:");  // no 100-continue round trip for large bodies
    const std::string url = config_.base_url + path;
    char errbuf[CURL_ERROR_SIZE] = {0};
    curl_easy_setopt(h, CURLOPT_URL, url.c_str());
    if (body) {
      hdrs = curl_slist_append(hdrs, "Content-Type: application/octet-stream");
      hdrs = curl_slist_append(hdrs, ("Inference-Header-Content-Length: " + std::to_string(header_length)).c_str());
      curl_easy_setopt(h, CURLOPT_POST, 1L);
      curl_easy_setopt(h, CURLOPT_POSTFIELDS, body->data());
      curl_easy_setopt(h, CURLOPT_POSTFIELDSIZE_LARGE, static_cast<curl_off_t>(body->size()));
    }
    curl_easy_setopt(h, CURLOPT_HTTPHEADER, hdrs);
    curl_easy_setopt(h, CURLOPT_WRITEFUNCTION, &on_body);
    curl_easy_setopt(h, CURLOPT_WRITEDATA, &sink);
    curl_easy_setopt(h, CURLOPT_HEADERFUNCTION, &on_header);
    curl_easy_setopt(h, CURLOPT_HEADERDATA, &sink);
    curl_easy_setopt(h, CURLOPT_TIMEOUT_MS, static_cast<long>(config_.timeout.count()));
    curl_easy_setopt(h, CURLOPT_CONNECTTIMEOUT_MS, static_cast<long>(config_.connect_timeout.count()));
    curl_easy_setopt(h, CURLOPT_NOSIGNAL, 1L);  // timeouts without SIGALRM: safe in threads
    curl_easy_setopt(h, CURLOPT_FOLLOWLOCATION, 0L);
    curl_easy_setopt(h, CURLOPT_ERRORBUFFER, errbuf);
    if (!config_.ca_file.empty()) curl_easy_setopt(h, CURLOPT_CAINFO, config_.ca_file.c_str());
#if LIBCURL_VERSION_NUM >= 0x075500
    curl_easy_setopt(h, CURLOPT_PROTOCOLS_STR, "http,https");
#endif
    const CURLcode rc = curl_easy_perform(h);
    long status = 0;
    curl_easy_getinfo(h, CURLINFO_RESPONSE_CODE, &status);
    curl_slist_free_all(hdrs);
    const std::string what = std::string(method) + " " + url;
    if (rc != CURLE_OK) {
      const std::string detail = errbuf[0] ? errbuf : curl_easy_strerror(rc);
      if (sink.overflow)
        return make_failure(Failure::kMalformedBody,
                            what + ": reply larger than " + std::to_string(kMaxReplyBytes) + " bytes");
      if (rc == CURLE_OPERATION_TIMEDOUT)
        return make_failure(Failure::kTimeout, what + ": no reply within " + std::to_string(config_.timeout.count()) +
                                                   " ms (" + detail + ")");
      return make_failure(Failure::kServerDown, what + ": " + detail);
    }
    HttpReply r;
    r.status = status;
    r.body = std::move(sink.body);
    r.header_length = sink.header_length;
    return r;
  }

  TransportConfig config_;
  CURL* handle_ = nullptr;
};

}  // namespace

std::unique_ptr<Transport> make_curl_transport(const TransportConfig& config) {
  return std::make_unique<CurlTransport>(config);
}

}  // namespace grasp::kserve
