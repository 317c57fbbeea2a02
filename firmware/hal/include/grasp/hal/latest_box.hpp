#pragma once
// Latest-wins single-slot mailbox between exactly one writer thread and one reader thread.
//
// A wait-free triple buffer: the writer fills its private back slot and swaps it with the
// shared middle slot in one atomic exchange; the reader swaps the middle slot with its private
// front slot when a fresh value is there. Neither side ever blocks or spins, and no value is
// copied on the reader side -- the reader borrows latest() until its next refresh().
// Older values the reader never saw are dropped (that is the point: the RT loop wants the
// newest detections, not a queue).
//
// RT-safety: refresh()/latest() (reader) are RT-safe. publish() is RT-safe; writing into back()
// allocates only if T's assignment does (reuse capacity to avoid it).
// T must be default-constructible; the three slots are constructed up front.

#include <array>
#include <atomic>
#include <cstdint>
#include <utility>

namespace grasp::hal {

template <typename T>
class LatestBox {
 public:
  LatestBox() = default;
  explicit LatestBox(const T& init) : slots_{init, init, init} {}
  LatestBox(const LatestBox&) = delete;
  LatestBox& operator=(const LatestBox&) = delete;

  // --- writer thread ---
  // The slot the writer owns; fill it, then publish().
  T& back() noexcept { return slots_[back_]; }
  void publish() noexcept {
    const std::uint8_t old = middle_.exchange(static_cast<std::uint8_t>(back_ | kFresh), std::memory_order_acq_rel);
    back_ = static_cast<std::uint8_t>(old & kIndexMask);
    published_.fetch_add(1, std::memory_order_relaxed);
  }
  template <typename U>
  void put(U&& value) {
    back() = std::forward<U>(value);
    publish();
  }

  // --- reader thread ---
  // Takes the newest published value if there is one. Returns true when latest() changed.
  bool refresh() noexcept {
    if ((middle_.load(std::memory_order_relaxed) & kFresh) == 0) return false;
    const std::uint8_t old = middle_.exchange(front_, std::memory_order_acq_rel);
    front_ = static_cast<std::uint8_t>(old & kIndexMask);
    return true;
  }
  // The value taken by the last successful refresh() (a default T before the first).
  [[nodiscard]] const T& latest() const noexcept { return slots_[front_]; }

  // Number of publish() calls so far (any thread; for stats).
  [[nodiscard]] std::uint64_t published() const noexcept { return published_.load(std::memory_order_relaxed); }

 private:
  static constexpr std::uint8_t kFresh = 0x4;
  static constexpr std::uint8_t kIndexMask = 0x3;
  std::array<T, 3> slots_{};
  alignas(64) std::atomic<std::uint8_t> middle_{0};
  alignas(64) std::uint8_t back_ = 1;   // writer-private
  alignas(64) std::uint8_t front_ = 2;  // reader-private
  std::atomic<std::uint64_t> published_{0};
};

}  // namespace grasp::hal
