#pragma once
// The "kserve" detector: GroundingDINO on a KServe v2 inference server (Triton, KServe, MLServer,
// OpenVINO Model Server) over HTTP/REST with the binary tensor extension, through libcurl. This
// is the network edge; every protocol rule it follows is the pure grasp_perception code
// (kserve_protocol.hpp, kserve_gdino.hpp).
//
// Lifecycle: create() (token, server readiness, model readiness, model metadata checked against
// the tensors sent, tokenizer) -> detect() per frame -> destroy. Like every Detector, one
// detector per thread; any number of detectors in one process share one bound on the requests in
// flight (InFlightLimiter::process(), sized by the last created detector's max_in_flight).
// Failures are named errors (kserve::failure_of): server down, model not ready, wrong shape,
// timeout, malformed body, request rejected (401/403 token, 4xx, 503 after the retries).

#include <chrono>
#include <condition_variable>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "grasp/perception/detector.hpp"
#include "grasp/perception/kserve_gdino.hpp"

namespace grasp::kserve {

struct HttpReply {
  long status = 0;
  std::string body;
  std::optional<std::size_t> header_length;  // Inference-Header-Content-Length, when sent
};

// One HTTP connection (kept alive between requests). Transport failures are named kserve
// failures: server down (refused, DNS, TLS) or timeout.
class Transport {
 public:
  virtual ~Transport() = default;
  virtual Result<HttpReply> get(const std::string& path) = 0;
  virtual Result<HttpReply> post(const std::string& path, const std::string& body, std::size_t header_length) = 0;
};

struct TransportConfig {
  std::string base_url;  // no trailing slash
  std::string token;     // sent as "Authorization: Bearer <token>" when not empty
  std::string ca_file;
  std::chrono::milliseconds timeout{5000};
  std::chrono::milliseconds connect_timeout{2000};
};
std::unique_ptr<Transport> make_curl_transport(const TransportConfig& config);

// A counting semaphore whose capacity may change while it is held (a later detector's
// max_in_flight applies to the next acquire).
class InFlightLimiter {
 public:
  explicit InFlightLimiter(int capacity = 4) : capacity_(capacity) {}
  static InFlightLimiter& process();  // the one all kserve detectors of the process share

  void set_capacity(int capacity);
  // False when no slot freed up within the timeout.
  bool acquire(std::chrono::milliseconds timeout);
  void release();
  [[nodiscard]] int in_flight() const;
  [[nodiscard]] int peak() const;  // the most held at once since construction

 private:
  mutable std::mutex mu_;
  std::condition_variable cv_;
  int capacity_;
  int held_ = 0;
  int peak_ = 0;
};

struct KserveOptions {
  // How a 503 backoff waits; tests record instead of sleeping.
  std::function<void(std::chrono::milliseconds)> sleep_for;
  // Environment lookup for token_env (default: std::getenv).
  std::function<const char*(const char*)> getenv;
  // The connection (default: libcurl to config.url); tests may inject their own.
  std::function<std::unique_ptr<Transport>(const TransportConfig&)> make_transport;
  InFlightLimiter* limiter = nullptr;  // default: InFlightLimiter::process()
};

// The token the config names: token_file's first line, else the env variable token_env, else
// the inline token. kNotFound names an unreadable token_file.
Result<std::string> resolve_token(const perception::KserveConfig& config,
                                  const std::function<const char*(const char*)>& getenv);

class KserveDetector final : public perception::Detector {
 public:
  static Result<std::unique_ptr<KserveDetector>> create(const perception::KserveConfig& config,
                                                        KserveOptions options = {});
  ~KserveDetector() override;

  Result<std::vector<Detection>> detect(const image::RgbImage& image, std::span<const std::string> queries) override;
  // Several frames with the same queries in one request (the batch dimension); the model must
  // declare a variable batch or exactly frames.size().
  Result<std::vector<std::vector<Detection>>> detect_frames(std::span<const image::RgbImage* const> images,
                                                            std::span<const std::string> queries);
  // The detector service's batch (frames of several robots): frames that share their queries go in
  // one request each (the batch dimension), up to max_batch(); a model with a fixed batch takes
  // only groups of exactly that size, other frames go one per request.
  std::vector<Result<std::vector<Detection>>> detect_batch(
      std::span<const image::RgbImage* const> images, std::span<const std::span<const std::string>> queries) override;
  [[nodiscard]] std::size_t max_batch() const noexcept override { return max_frames_per_request(); }
  [[nodiscard]] std::string_view name() const noexcept override { return "kserve"; }
  // The largest batch one request may carry (the declared batch, or 8 when it is variable).
  [[nodiscard]] std::size_t max_frames_per_request() const noexcept;
  [[nodiscard]] const perception::KserveGdinoModel& served_model() const noexcept;

  struct Timings {
    double preprocess_us = 0, round_trip_us = 0, postprocess_us = 0;
    int attempts = 0;  // 1 + the 503 retries of the last request
  };
  [[nodiscard]] const Timings& last_timings() const noexcept { return timings_; }

 private:
  struct Impl;
  explicit KserveDetector(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
  Timings timings_;
};

}  // namespace grasp::kserve
