#include "grasp/app/rt_loop.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/prctl.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>

#include <spdlog/spdlog.h>

namespace grasp::app {

Status validate(const LoopConfig& c) {
  if (!(c.rate_hz >= 1.0 && c.rate_hz <= 1000.0)) {
    return make_error(ErrorCode::kInvalidArgument,
                      "loop.rate_hz: must be in [1, 1000], got " + std::to_string(c.rate_hz));
  }
  if (c.rt_priority < 1 || c.rt_priority > 99) {
    return make_error(ErrorCode::kInvalidArgument,
                      "loop.rt_priority: must be in [1, 99], got " + std::to_string(c.rt_priority));
  }
  if (c.cpu < -1 || c.cpu > 1023) {
    return make_error(ErrorCode::kInvalidArgument,
                      "loop.cpu: must be -1 (no pinning) or in [0, 1023], got " + std::to_string(c.cpu));
  }
  if (c.histogram_max_us < 100 || c.histogram_max_us > 1'000'000) {
    return make_error(ErrorCode::kInvalidArgument, "loop.histogram_max_us: must be in [100, 1000000]");
  }
  return {};
}

std::int64_t period_us(const LoopConfig& c) noexcept {
  return std::max<std::int64_t>(1, static_cast<std::int64_t>(std::llround(1e6 / c.rate_hz)));
}

RtLoop::RtLoop(hal::Clock& clock, const LoopConfig& config)
    : clock_(clock), period_us_(app::period_us(config)), stats_(config.histogram_max_us) {}

void RtLoop::reset_stats() noexcept {
  stats_.ticks = stats_.overruns = stats_.missed_periods = 0;
  stats_.wake_latency_us.reset();
  stats_.compute_us.reset();
}

void RtLoop::run(TickTask& task, const std::atomic<bool>& stop, std::uint64_t max_ticks) noexcept {
  std::int64_t next = clock_.now_us() + period_us_;
  std::uint64_t done = 0;
  while (!stop.load(std::memory_order_relaxed) && (max_ticks == 0 || done < max_ticks)) {
    clock_.sleep_until_us(next);
    const std::int64_t woke = clock_.now_us();
    const TickInfo info{stats_.ticks, next, woke, period_us_};
    task.read(info);
    task.update(info);
    task.write(info);
    const std::int64_t finished = clock_.now_us();
    stats_.wake_latency_us.record(woke - next);
    stats_.compute_us.record(finished - woke);
    ++stats_.ticks;
    ++done;
    live_ticks_.store(stats_.ticks, std::memory_order_relaxed);
    next += period_us_;
    if (finished > next) {
      // Skip the deadlines we already missed instead of running them back to back.
      const std::int64_t missed = (finished - next) / period_us_ + 1;
      next += missed * period_us_;
      ++stats_.overruns;
      stats_.missed_periods += static_cast<std::uint64_t>(missed);
      live_overruns_.store(stats_.overruns, std::memory_order_relaxed);
    }
  }
}

std::string RealtimeReport::summary() const {
  std::string s;
  s += sched_fifo ? "SCHED_FIFO" : "SCHED_OTHER";
  s += memory_locked ? ", memory locked" : ", memory not locked";
  s += pinned ? ", pinned" : "";
  s += rt_kernel ? ", PREEMPT_RT kernel" : ", non-RT kernel";
  return s;
}

void prefault_stack(std::size_t bytes) noexcept {
  // volatile keeps the compiler from dropping the writes; alloca-free, bounded by the caller.
  constexpr std::size_t kChunk = std::size_t{16} * 1024;
  volatile unsigned char buf[kChunk];
  for (std::size_t i = 0; i < kChunk; i += 4096) buf[i] = 0;
  if (bytes > kChunk) prefault_stack(bytes - kChunk);
  buf[0] = buf[kChunk - 1];
}

bool kernel_is_realtime(const std::string& path) {
  std::ifstream in(path);
  int v = 0;
  return in && (in >> v) && v == 1;
}

RealtimeReport make_thread_realtime(const LoopConfig& config, std::size_t prefault_stack_bytes) {
  RealtimeReport r;
  r.rt_kernel = kernel_is_realtime();
  if (!r.rt_kernel) {
    spdlog::warn("rt: kernel is not PREEMPT_RT (/sys/kernel/realtime absent); expect wake-up latency spikes of ms");
  }
  if (config.lock_memory) {
    if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
      r.memory_locked = true;
    } else {
      spdlog::warn(
          "rt: mlockall failed ({}); page faults may delay ticks (needs CAP_IPC_LOCK or a higher "
          "RLIMIT_MEMLOCK)",
          std::strerror(errno));
    }
  }
  sched_param sp{};
  sp.sched_priority = config.rt_priority;
  if (const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp); rc == 0) {
    r.sched_fifo = true;
  } else {
    spdlog::warn("rt: SCHED_FIFO {} not permitted ({}); running SCHED_OTHER (needs CAP_SYS_NICE or RLIMIT_RTPRIO)",
                 config.rt_priority, std::strerror(rc));
  }
  // Normal threads get 50 µs of timer slack; RT threads should get none whatever the kernel version.
  (void)prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);
  if (config.cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(config.cpu, &set);
    if (const int rc = pthread_setaffinity_np(pthread_self(), sizeof(set), &set); rc == 0) {
      r.pinned = true;
    } else {
      spdlog::warn("rt: cannot pin the loop to CPU {} ({})", config.cpu, std::strerror(rc));
    }
  }
  prefault_stack(prefault_stack_bytes);
  return r;
}

}  // namespace grasp::app
