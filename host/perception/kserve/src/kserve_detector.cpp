#include "grasp/kserve/kserve_detector.hpp"

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <optional>
#include <thread>

namespace grasp::kserve {
namespace {

namespace gp = grasp::perception;
using gp::kserve::Failure;
using gp::kserve::make_failure;

// A variable batch dimension still wants a bound per request: the server's own max_batch_size
// is not part of the v2 metadata.
constexpr std::size_t kVariableBatchLimit = 8;

double us_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
}

std::string status_text(const HttpReply& r) {
  std::string body = r.body.substr(0, 200);
  std::replace(body.begin(), body.end(), '\n', ' ');
  return "HTTP " + std::to_string(r.status) + (body.empty() ? "" : " (" + body + ")");
}

Error rejected(const std::string& what, const HttpReply& r) {
  if (r.status == 401 || r.status == 403)
    return make_failure(Failure::kRejected, what + ": " + status_text(r) + ": the bearer token was refused");
  return make_failure(Failure::kRejected, what + ": " + status_text(r));
}

class SlotGuard {
 public:
  explicit SlotGuard(InFlightLimiter& l) : l_(l) {}
  ~SlotGuard() { l_.release(); }
  SlotGuard(const SlotGuard&) = delete;
  SlotGuard& operator=(const SlotGuard&) = delete;

 private:
  InFlightLimiter& l_;
};

}  // namespace

InFlightLimiter& InFlightLimiter::process() {
  static InFlightLimiter limiter;
  return limiter;
}

void InFlightLimiter::set_capacity(int capacity) {
  {
    std::lock_guard lock(mu_);
    capacity_ = std::max(capacity, 1);
  }
  cv_.notify_all();
}

bool InFlightLimiter::acquire(std::chrono::milliseconds timeout) {
  std::unique_lock lock(mu_);
  if (!cv_.wait_for(lock, timeout, [&] { return held_ < capacity_; })) return false;
  ++held_;
  peak_ = std::max(peak_, held_);
  return true;
}

void InFlightLimiter::release() {
  {
    std::lock_guard lock(mu_);
    --held_;
  }
  cv_.notify_one();
}

int InFlightLimiter::in_flight() const {
  std::lock_guard lock(mu_);
  return held_;
}

int InFlightLimiter::peak() const {
  std::lock_guard lock(mu_);
  return peak_;
}

Result<std::string> resolve_token(const gp::KserveConfig& c, const std::function<const char*(const char*)>& getenv) {
  if (!c.token_file.empty()) {
    std::ifstream in(c.token_file);
    std::string line;
    if (!in || !std::getline(in, line))
      return make_error(ErrorCode::kNotFound, "kserve.token_file: cannot read \"" + c.token_file + "\"");
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
    return line;
  }
  if (!c.token_env.empty()) {
    const char* v = getenv ? getenv(c.token_env.c_str()) : std::getenv(c.token_env.c_str());
    if (v && *v) return std::string(v);
  }
  return c.token;
}

struct KserveDetector::Impl {
  gp::KserveConfig config;
  KserveOptions options;
  std::unique_ptr<Transport> transport;
  gp::WordPieceTokenizer tokenizer;
  gp::KserveGdinoModel model;
  InFlightLimiter* limiter = nullptr;
  gp::EncodedCaption caption;
  std::vector<gp::GdinoImageInput> frames;
  std::uint64_t next_id = 1;

  Impl(gp::KserveConfig c, KserveOptions o, gp::WordPieceTokenizer t)
      : config(std::move(c)), options(std::move(o)), tokenizer(std::move(t)) {}

  void sleep(std::chrono::milliseconds d) const {
    if (options.sleep_for)
      options.sleep_for(d);
    else
      std::this_thread::sleep_for(d);
  }

  Status check_ready() {
    auto health = transport->get("/v2/health/ready");
    if (!health) return health.error();
    if (health->status == 401 || health->status == 403) return rejected("GET /v2/health/ready", *health);
    if (health->status != 200)
      return make_failure(Failure::kServerDown, config.url + "/v2/health/ready answered " + status_text(*health));
    const std::string path = gp::kserve_model_path(config);
    auto ready = transport->get(path + "/ready");
    if (!ready) return ready.error();
    if (ready->status == 401 || ready->status == 403) return rejected("GET " + path + "/ready", *ready);
    if (ready->status != 200)
      return make_failure(Failure::kModelNotReady, "model \"" + config.model + "\"" +
                                                       (config.version.empty() ? "" : " version " + config.version) +
                                                       " at " + config.url + ": " + status_text(*ready));
    return {};
  }

  Status read_metadata() {
    const std::string path = gp::kserve_model_path(config);
    auto md = transport->get(path);
    if (!md) return md.error();
    if (md->status != 200) return rejected("GET " + path, *md);
    auto parsed = gp::kserve::parse_model_metadata(md->body);
    if (!parsed) return parsed.error();
    auto m = gp::check_gdino_metadata(*parsed, config);
    if (!m)
      return make_error(m.error().code, m.error().message + " (model \"" + config.model + "\" at " + config.url + ")");
    model = std::move(*m);
    return {};
  }

  // POST with the 503 retries; a slot of the shared limiter is held per attempt, not across the
  // backoff, so a busy server does not starve the other robots' requests.
  Result<HttpReply> infer(const gp::kserve::InferRequest& req, int& attempts) {
    const std::string path = gp::kserve_model_path(config) + "/infer";
    auto backoff = std::chrono::milliseconds(config.backoff_initial_ms);
    for (attempts = 1;; ++attempts) {
      if (!limiter->acquire(std::chrono::milliseconds(config.timeout_ms)))
        return make_failure(Failure::kTimeout, "no free request slot within " + std::to_string(config.timeout_ms) +
                                                   " ms (max_in_flight " + std::to_string(config.max_in_flight) + ")");
      Result<HttpReply> r = [&] {
        SlotGuard slot(*limiter);
        return transport->post(path, req.body, req.header_length);
      }();
      if (!r) return r.error();
      if (r->status == 200) return r;
      if (r->status != 503) return rejected("POST " + path, *r);
      if (attempts > config.max_retries)
        return make_failure(Failure::kRejected, "POST " + path + ": still 503 (busy) after " +
                                                    std::to_string(config.max_retries) + " retries");
      sleep(backoff);
      backoff = std::min(backoff * 2, std::chrono::milliseconds(config.backoff_max_ms));
    }
  }
};

KserveDetector::KserveDetector(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
KserveDetector::~KserveDetector() = default;

Result<std::unique_ptr<KserveDetector>> KserveDetector::create(const gp::KserveConfig& config, KserveOptions options) {
  auto token = resolve_token(config, options.getenv);
  if (!token) return token.error();
  if (auto st = gp::kserve_check_token_transport(config.url, !token->empty()); !st) return st.error();
  auto tok = gp::WordPieceTokenizer::from_file(config.vocab);
  if (!tok) return tok.error();
  auto impl = std::make_unique<Impl>(config, std::move(options), std::move(tok).value());
  TransportConfig tc;
  tc.base_url = config.url;
  while (!tc.base_url.empty() && tc.base_url.back() == '/') tc.base_url.pop_back();
  tc.token = std::move(*token);
  tc.ca_file = config.ca_file;
  tc.timeout = std::chrono::milliseconds(config.timeout_ms);
  tc.connect_timeout = std::chrono::milliseconds(config.connect_timeout_ms);
  impl->transport = impl->options.make_transport ? impl->options.make_transport(tc) : make_curl_transport(tc);
  impl->limiter = impl->options.limiter ? impl->options.limiter : &InFlightLimiter::process();
  impl->limiter->set_capacity(config.max_in_flight);
  if (auto st = impl->check_ready(); !st) return st.error();
  if (auto st = impl->read_metadata(); !st) return st.error();
  return std::unique_ptr<KserveDetector>(new KserveDetector(std::move(impl)));
}

std::size_t KserveDetector::max_frames_per_request() const noexcept {
  return impl_->model.batch > 0 ? static_cast<std::size_t>(impl_->model.batch) : kVariableBatchLimit;
}

const gp::KserveGdinoModel& KserveDetector::served_model() const noexcept { return impl_->model; }

std::vector<Result<std::vector<Detection>>> KserveDetector::detect_batch(
    std::span<const image::RgbImage* const> images, std::span<const std::span<const std::string>> queries) {
  if (images.size() != queries.size()) return Detector::detect_batch(images, queries);  // its named errors
  const auto same = [](std::span<const std::string> x, std::span<const std::string> y) {
    return std::equal(x.begin(), x.end(), y.begin(), y.end());
  };
  const std::size_t n = images.size();
  const std::size_t fixed = impl_->model.batch > 0 ? static_cast<std::size_t>(impl_->model.batch) : 0;
  std::vector<std::optional<Result<std::vector<Detection>>>> got(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (got[i]) continue;
    std::vector<std::size_t> group = {i};
    for (std::size_t j = i + 1; j < n && group.size() < max_frames_per_request(); ++j) {
      if (!got[j] && same(queries[i], queries[j]) && std::find(group.begin(), group.end(), j) == group.end())
        group.push_back(j);
    }
    if (group.size() == 1 || (fixed != 0 && group.size() != fixed)) {
      for (std::size_t g : group) got[g] = detect(*images[g], queries[g]);
      continue;
    }
    std::vector<const image::RgbImage*> frames;
    for (std::size_t g : group) frames.push_back(images[g]);
    auto r = detect_frames(frames, queries[i]);
    for (std::size_t k = 0; k < group.size(); ++k) {
      if (r.ok())
        got[group[k]] = std::move((*r)[k]);
      else
        got[group[k]] = r.error();
    }
  }
  std::vector<Result<std::vector<Detection>>> out;
  out.reserve(n);
  for (auto& g : got) out.push_back(std::move(*g));
  return out;
}

Result<std::vector<Detection>> KserveDetector::detect(const image::RgbImage& image,
                                                      std::span<const std::string> queries) {
  const image::RgbImage* one[] = {&image};
  auto r = detect_frames(one, queries);
  if (!r) return r.error();
  return std::move(r->front());
}

Result<std::vector<std::vector<Detection>>> KserveDetector::detect_frames(
    std::span<const image::RgbImage* const> images, std::span<const std::string> queries) {
  Impl& m = *impl_;
  if (images.empty()) return std::vector<std::vector<Detection>>{};
  if (images.size() > max_frames_per_request())
    return make_error(ErrorCode::kInvalidArgument, "kserve: " + std::to_string(images.size()) +
                                                       " frames in one request; the model takes at most " +
                                                       std::to_string(max_frames_per_request()));
  const auto t0 = std::chrono::steady_clock::now();
  gp::CaptionOptions copt;
  copt.pad_to = m.model.text_length;
  if (auto st = gp::encode_caption_into(m.tokenizer, queries, copt, m.caption); !st) return st.error();
  m.frames.resize(std::max(m.frames.size(), images.size()));
  std::vector<const gp::GdinoImageInput*> views;
  for (std::size_t i = 0; i < images.size(); ++i) {
    const image::RgbImage& img = *images[i];
    if (!img.valid()) return make_error(ErrorCode::kInvalidArgument, "kserve: image is not valid RGB8");
    const auto layout = gp::gdino_input_layout({static_cast<int>(img.width), static_cast<int>(img.height)},
                                               m.model.canvas, m.config.resize_short_side, m.config.resize_max_side);
    if (!layout) return layout.error();
    if (auto st = gp::gdino_fill_input(img, *layout, m.frames[i]); !st) return st.error();
    views.push_back(&m.frames[i]);
  }
  auto req = gp::encode_gdino_request(m.model, m.caption, views, "grasp-" + std::to_string(m.next_id++));
  if (!req) return req.error();
  timings_.preprocess_us = us_since(t0);
  const auto t1 = std::chrono::steady_clock::now();
  auto reply = m.infer(*req, timings_.attempts);
  if (!reply) return reply.error();
  timings_.round_trip_us = us_since(t1);
  const auto t2 = std::chrono::steady_clock::now();
  auto outputs = gp::kserve::parse_infer_response(reply->body, reply->header_length);
  if (!outputs) return outputs.error();
  auto dets = gp::gdino_detections_from_outputs(m.model, *outputs, images.size(), m.caption, queries, m.config.post);
  timings_.postprocess_us = us_since(t2);
  return dets;
}

}  // namespace grasp::kserve
