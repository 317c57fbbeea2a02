#pragma once
// Bounded condition waits for tests that cross threads: poll `pred` until it holds or the
// deadline passes. The deadline is a failure bound, never the thing being waited for.
#include <chrono>
#include <thread>

namespace grasp::testing {

template <typename Pred>
bool wait_until(Pred pred, int timeout_ms = 5000) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  while (!pred()) {
    if (std::chrono::steady_clock::now() > until) return false;
    std::this_thread::sleep_for(std::chrono::microseconds(500));
  }
  return true;
}

}  // namespace grasp::testing
