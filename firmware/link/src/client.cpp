// The public Client API; the work is in Client::Impl (client_impl.hpp): connection.cpp,
// receive.cpp, send_path.cpp.
#include "grasp/link/client.hpp"

#include <time.h>

#include <stdexcept>

#include <spdlog/spdlog.h>

#include "client_impl.hpp"
#include "grasp/session/handshake.hpp"

namespace grasp::link {
namespace asio = boost::asio;

namespace {

std::int64_t monotonic_now_us() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000 + ts.tv_nsec / 1000;
}

}  // namespace

Status validate(const ClientConfig& cfg) {
  if (cfg.host.empty()) return make_error(ErrorCode::kInvalidArgument, "link.host: must not be empty");
  if (cfg.port == 0) return make_error(ErrorCode::kInvalidArgument, "link.port: must be in [1, 65535], got 0");
  if (cfg.robot_name.empty() || cfg.robot_name.size() > proto::kMaxNameLength) {
    return make_error(ErrorCode::kInvalidArgument,
                      "link.robot_name: must be 1.." + std::to_string(proto::kMaxNameLength) + " characters");
  }
  if (auto s = session::validate_psk(cfg.psk, cfg.allow_unsigned); !s) return s;
  if (auto s = session::validate(cfg.heartbeat); !s) return s;
  if (cfg.connect_timeout_ms < 1)
    return make_error(ErrorCode::kInvalidArgument, "link.connect_timeout_ms: must be >= 1");
  if (cfg.handshake_timeout_ms < 1)
    return make_error(ErrorCode::kInvalidArgument, "link.handshake_timeout_ms: must be >= 1");
  if (cfg.max_payload < 1024) return make_error(ErrorCode::kInvalidArgument, "link.max_payload: must be >= 1024");
  if (cfg.max_thread_restarts < 0) return make_error(ErrorCode::kInvalidArgument, "max_thread_restarts: must be >= 0");
  if (cfg.thread_restart_delay_ms < 1 || cfg.thread_restart_max_delay_ms < cfg.thread_restart_delay_ms) {
    return make_error(ErrorCode::kInvalidArgument,
                      "thread_restart_delay_ms: must be >= 1 and at most thread_restart_max_delay_ms");
  }
  if (cfg.max_errors_per_connection < 1) {
    return make_error(ErrorCode::kInvalidArgument, "link.max_errors_per_connection: must be >= 1");
  }
  return session::validate(cfg.backoff);
}

Result<std::unique_ptr<Client>> Client::create(ClientConfig config, ClientHooks hooks) {
  if (auto s = validate(config); !s) return s.error();
  if (!config.now_us) config.now_us = monotonic_now_us;
  return std::unique_ptr<Client>(new Client(std::make_unique<Impl>(std::move(config), std::move(hooks))));
}

Client::Client(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

Client::~Client() { stop(); }

void Client::start() {
  Impl& d = *impl_;
  if (d.started.exchange(true)) return;
  d.started_us = d.now();
  d.guard.emplace(d.io.get_executor());
  asio::post(d.io, [&d] { d.connect(); });
  d.thread = std::thread([&d] { d.run_thread(); });
}

void Client::stop() noexcept {
  Impl& d = *impl_;
  if (!d.thread.joinable()) return;
  asio::post(d.io, [&d] { d.stop_on_thread(); });
  d.thread.join();
}

bool Client::submit_frame(CameraId camera, std::int64_t capture_us, std::uint16_t width, std::uint16_t height,
                          std::span<const std::uint8_t> jpeg) {
  Impl& d = *impl_;
  if (!d.up.load(std::memory_order_acquire) || width == 0 || height == 0 || jpeg.size() < 2) return false;
  return d.tx.submit_frame(camera, capture_us, width, height, jpeg);
}

void Client::submit_telemetry(const proto::TelemetryMsg& telemetry) {
  std::lock_guard<std::mutex> lock(impl_->telemetry_mu);
  impl_->telemetry = telemetry;
}

bool Client::telemetry_pending() const {
  std::lock_guard<std::mutex> lock(impl_->telemetry_mu);
  return impl_->telemetry.has_value();
}

hal::LatestBox<DetectionUpdate>& Client::detections(CameraId camera) noexcept {
  return impl_->det_boxes[detail::cam_index(camera)];
}

hal::LatestBox<TaskUpdate>& Client::tasks() noexcept { return impl_->task_box; }

LinkStatus Client::status() const noexcept {
  return LinkStatus{impl_->up.load(std::memory_order_acquire), impl_->last_rx_us.load(std::memory_order_relaxed),
                    impl_->sessions.load(std::memory_order_relaxed), impl_->tag.load(std::memory_order_relaxed),
                    impl_->failed.load(std::memory_order_relaxed)};
}

ClientStats Client::stats() const { return impl_->st.snapshot(); }

const ClientConfig& Client::config() const noexcept { return impl_->cfg; }

void Client::inject_thread_fault_for_test(const std::string& what) {
  asio::post(impl_->io, [what] { throw std::runtime_error(what); });
}

}  // namespace grasp::link
