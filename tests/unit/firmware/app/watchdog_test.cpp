// The loop watchdog against a fake systemd: an AF_UNIX datagram socket bound in the test and
// named by NOTIFY_SOCKET, which sd_notify honours. The loop is a real RtLoop on a ManualClock:
// a stalled loop is one that is not run.
#include "grasp/app/watchdog.hpp"

#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <string>
#include <vector>

#include "fake_servo.hpp"
#include "grasp/app/output_gate.hpp"
#include "grasp/app/rt_loop.hpp"
#include "grasp/hal/clock.hpp"
#include "grasp/testing/temp_dir.hpp"

using namespace grasp::app;
using grasp::app::testing::FakeServo;
namespace hal = grasp::hal;

namespace {

// A bound datagram socket standing in for systemd's notify socket.
class FakeSystemd {
 public:
  FakeSystemd() {
    path_ = (dir_.path() / "notify").string();
    fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    path_.copy(addr.sun_path, sizeof(addr.sun_path) - 1);
    EXPECT_EQ(::bind(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)), 0);
    ::setenv("NOTIFY_SOCKET", path_.c_str(), 1);
  }
  ~FakeSystemd() {
    ::unsetenv("NOTIFY_SOCKET");
    ::close(fd_);
  }
  // Everything sent so far (sd_notify's sendmsg has returned, so it is queued here).
  std::vector<std::string> take() {
    std::vector<std::string> out;
    char buf[4096];
    for (;;) {
      const ssize_t n = ::recv(fd_, buf, sizeof buf, MSG_DONTWAIT);
      if (n < 0) break;
      out.emplace_back(buf, static_cast<std::size_t>(n));
    }
    return out;
  }

 private:
  grasp::testing::TempDir dir_;
  std::string path_;
  int fd_ = -1;
};

class NopTask final : public TickTask {
 public:
  void read(const TickInfo&) noexcept override {}
  void update(const TickInfo&) noexcept override {}
  void write(const TickInfo&) noexcept override {}
};

int count(const std::vector<std::string>& msgs, const std::string& prefix) {
  int n = 0;
  for (const auto& m : msgs) n += m.rfind(prefix, 0) == 0 ? 1 : 0;
  return n;
}

struct Rig {
  hal::ManualClock clock{0};
  RtLoop loop{clock, LoopConfig{}};  // 50 Hz
  NopTask task;
  std::atomic<bool> stop{false};
  int stalls = 0;
  LoopWatchdog dog{WatchdogConfig{500'000, 1'000'000, "test"}, [this] { return loop.live_ticks(); },
                   [this] { ++stalls; }};
  // One loop tick (20 ms of loop clock), then a watchdog check at the loop's time.
  void tick_and_check() {
    loop.run(task, stop, 1);
    dog.check(clock.now_us());
  }
};

}  // namespace

TEST(LoopWatchdog, ReadyComesOnlyAfterTheFirstTick) {
  FakeSystemd systemd;
  Rig r;
  r.dog.check(0);
  r.dog.check(100'000);
  EXPECT_TRUE(systemd.take().empty()) << "nothing before the loop has ticked";
  r.tick_and_check();
  const auto msgs = systemd.take();
  ASSERT_EQ(msgs.size(), 1u);
  EXPECT_EQ(msgs[0], "READY=1\nSTATUS=test");
  EXPECT_TRUE(r.dog.ready());
}

TEST(LoopWatchdog, PingsWhileTheLoopTicksAndStopsForGoodWhenItStalls) {
  FakeSystemd systemd;
  Rig r;
  for (int i = 0; i < 150; ++i) r.tick_and_check();  // 3 s of a ticking loop
  auto msgs = systemd.take();
  EXPECT_EQ(count(msgs, "READY=1"), 1);
  EXPECT_EQ(count(msgs, "WATCHDOG=1"), 2);  // every 1 s (half of a 2 s WatchdogSec)
  EXPECT_EQ(r.stalls, 0);

  // The loop stops ticking; the watchdog thread goes on checking on the same clock. Within the
  // stall limit the last ticks still count (one ping may fall due there), then nothing.
  const std::int64_t stalled_at = r.clock.now_us();
  std::int64_t t = stalled_at;
  while (!r.dog.stalled() && t < stalled_at + 5'000'000) r.dog.check(t += 100'000);
  EXPECT_EQ(t, stalled_at + 600'000) << "the first check past the 500 ms limit";
  msgs = systemd.take();
  EXPECT_LE(count(msgs, "WATCHDOG=1"), 1);
  EXPECT_EQ(count(msgs, "STATUS=rt loop stalled"), 1);
  EXPECT_EQ(r.stalls, 1);
  for (; t <= stalled_at + 5'000'000; t += 100'000) r.dog.check(t);
  msgs = systemd.take();
  EXPECT_EQ(count(msgs, "WATCHDOG=1"), 0) << "no ping for a loop that does not tick";
  EXPECT_EQ(r.stalls, 1) << "the stall reaction runs once";

  // Even if the loop comes back, the process stays unfed: systemd restarts it.
  for (int i = 0; i < 100; ++i) r.tick_and_check();
  EXPECT_EQ(count(systemd.take(), "WATCHDOG=1"), 0);
}

TEST(LoopWatchdog, APauseShorterThanTheStallLimitIsNotAStall) {
  FakeSystemd systemd;
  Rig r;
  r.tick_and_check();
  r.dog.check(r.clock.now_us() + 450'000);
  EXPECT_FALSE(r.dog.stalled());
  EXPECT_EQ(r.stalls, 0);
}

TEST(LoopWatchdog, WithoutANotifySocketNothingIsSentAndStallsAreStillCaught) {
  ::unsetenv("NOTIFY_SOCKET");
  Rig r;
  r.tick_and_check();
  EXPECT_TRUE(r.dog.ready());
  r.dog.check(r.clock.now_us() + 600'000);
  EXPECT_EQ(r.stalls, 1);
}

TEST(OutputGate, DisableSendsNoPulseOnEveryChannelAndRefusesLaterWrites) {
  FakeServo servo(7);
  OutputGate gate(servo);
  const std::array<std::uint16_t, 7> pulses{1500, 1500, 1500, 1500, 1500, 1500, 1500};
  EXPECT_EQ(gate.write_pulses_us(pulses), grasp::ErrorCode::kOk);
  EXPECT_EQ(servo.last[0], 1500);
  EXPECT_TRUE(gate.disable());
  EXPECT_TRUE(gate.disabled());
  for (std::size_t i = 0; i < 7; ++i) EXPECT_EQ(servo.last[i], 0) << "channel " << i;
  const std::uint64_t writes = servo.writes;
  EXPECT_EQ(gate.write_pulses_us(pulses), grasp::ErrorCode::kIo);
  EXPECT_EQ(servo.writes, writes) << "nothing reaches the servo after disable";
  EXPECT_TRUE(gate.disable());  // idempotent
}
