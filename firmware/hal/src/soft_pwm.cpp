#include "grasp/hal/soft_pwm.hpp"

#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <cstring>

#include <spdlog/spdlog.h>

namespace grasp::hal {

SoftPwmScheduler::SoftPwmScheduler(Clock& clock, std::span<GpioLine* const> lines, std::int64_t frame_period_us)
    : clock_(clock), count_(std::min(lines.size(), kMaxSoftPwmChannels)), frame_period_us_(frame_period_us) {
  std::copy_n(lines.begin(), count_, lines_.begin());
}

int SoftPwmScheduler::run_frame(std::int64_t frame_start_us, const PulseFrame& pulses_us) noexcept {
  // Falling edges in ascending pulse order; insertion sort on <= 16 items keeps this allocation-free.
  std::array<std::uint8_t, kMaxSoftPwmChannels> order{};
  std::size_t active = 0;
  for (std::size_t i = 0; i < count_; ++i) {
    if (pulses_us[i] == 0) continue;
    std::size_t j = active++;
    while (j > 0 && pulses_us[order[j - 1]] > pulses_us[i]) {
      order[j] = order[j - 1];
      --j;
    }
    order[j] = static_cast<std::uint8_t>(i);
  }
  int failures = 0;
  clock_.sleep_until_us(frame_start_us);
  for (std::size_t k = 0; k < active; ++k) {
    if (lines_[order[k]]->set(true) != ErrorCode::kOk) ++failures;
  }
  for (std::size_t k = 0; k < active; ++k) {
    const std::size_t ch = order[k];
    clock_.sleep_until_us(frame_start_us + pulses_us[ch]);
    if (lines_[ch]->set(false) != ErrorCode::kOk) ++failures;
  }
  return failures;
}

void SoftPwmScheduler::all_low() noexcept {
  for (std::size_t i = 0; i < count_; ++i) (void)lines_[i]->set(false);
}

Result<std::unique_ptr<SoftPwmServo>> SoftPwmServo::create(Clock& clock, std::vector<std::unique_ptr<GpioLine>> lines,
                                                           SoftPwmOptions options) {
  if (lines.empty() || lines.size() > kMaxSoftPwmChannels) {
    return make_error(ErrorCode::kInvalidArgument, "servo: soft-PWM needs 1.." + std::to_string(kMaxSoftPwmChannels) +
                                                       " lines, got " + std::to_string(lines.size()));
  }
  for (const auto& l : lines) {
    if (!l) return make_error(ErrorCode::kInvalidArgument, "servo: soft-PWM got a null GPIO line");
  }
  if (options.frame_period_us < kMaxPulseUs + 1000) {
    return make_error(ErrorCode::kInvalidArgument, "servo: soft-PWM frame_period_us must be >= 3500, got " +
                                                       std::to_string(options.frame_period_us));
  }
  return std::unique_ptr<SoftPwmServo>(new SoftPwmServo(clock, std::move(lines), options));
}

SoftPwmServo::SoftPwmServo(Clock& clock, std::vector<std::unique_ptr<GpioLine>> lines, SoftPwmOptions options)
    : clock_(clock),
      lines_(std::move(lines)),
      raw_lines_([this] {
        std::vector<GpioLine*> raw;
        for (auto& l : lines_) raw.push_back(l.get());
        return raw;
      }()),
      options_(options),
      scheduler_(clock_, raw_lines_, options.frame_period_us),
      pulses_(PulseFrame{}) {}

SoftPwmServo::~SoftPwmServo() { stop(); }

Status SoftPwmServo::start() {
  if (running_.load()) return {};
  scheduler_.all_low();
  running_.store(true);
  thread_ = std::thread([this] { thread_main(); });
  return {};
}

ErrorCode SoftPwmServo::write_pulses_us(std::span<const std::uint16_t> pulses_us) noexcept {
  if (!pulses_valid(pulses_us, lines_.size())) return ErrorCode::kInvalidArgument;
  PulseFrame& back = pulses_.back();
  back.fill(0);
  std::copy(pulses_us.begin(), pulses_us.end(), back.begin());
  pulses_.publish();
  return ErrorCode::kOk;
}

void SoftPwmServo::stop() noexcept {
  if (!running_.exchange(false)) return;
  if (thread_.joinable()) thread_.join();
  scheduler_.all_low();
}

void SoftPwmServo::thread_main() noexcept {
  sched_param sp{};
  sp.sched_priority = options_.rt_priority;
  if (const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp); rc != 0) {
    spdlog::warn("servo: soft-PWM thread runs without SCHED_FIFO {} ({}); expect more pulse jitter",
                 options_.rt_priority, std::strerror(rc));
  }
  const std::int64_t period = options_.frame_period_us;
  std::int64_t next = clock_.now_us() + period;
  while (running_.load(std::memory_order_relaxed)) {
    pulses_.refresh();
    const int failures = scheduler_.run_frame(next, pulses_.latest());
    if (failures > 0) line_errors_.fetch_add(static_cast<std::uint64_t>(failures), std::memory_order_relaxed);
    frames_.fetch_add(1, std::memory_order_relaxed);
    next += period;
    // A frame that started late must not be followed by a burst of short frames.
    const std::int64_t now = clock_.now_us();
    if (now > next) next += ((now - next) / period + 1) * period;
  }
}

}  // namespace grasp::hal
