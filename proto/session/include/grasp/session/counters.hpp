#pragma once
// A stats struct made of std::uint64_t counters (and arrays of them), kept as relaxed atomics
// and read as a plain snapshot, without a second list of its fields: the atomic store is an
// array of one slot per counter, addressed by member pointer, and a snapshot is the array's
// values bit_cast back to the struct.
//
//   CounterSet<ClientStats> c;  c.add(&ClientStats::frames_sent);  ClientStats s = c.snapshot();
//
// Any thread may add and snapshot; a snapshot is per counter, not one consistent instant.

#include <array>
#include <atomic>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <type_traits>

namespace grasp::session {

template <typename Stats>
class CounterSet {
  static_assert(std::is_trivially_copyable_v<Stats> && std::is_standard_layout_v<Stats>,
                "a stats struct is plain data");
  static_assert(sizeof(Stats) % sizeof(std::uint64_t) == 0 && std::has_unique_object_representations_v<Stats>,
                "a stats struct holds only std::uint64_t counters (no padding)");

 public:
  static constexpr std::size_t kCount = sizeof(Stats) / sizeof(std::uint64_t);
  using Field = std::uint64_t Stats::*;

  void add(Field f, std::uint64_t n = 1) noexcept { slot(f).fetch_add(n, std::memory_order_relaxed); }
  void sub(Field f, std::uint64_t n = 1) noexcept { slot(f).fetch_sub(n, std::memory_order_relaxed); }
  // Element i of an array member; out of range is ignored.
  template <std::size_t N>
  void add(std::array<std::uint64_t, N> Stats::*f, std::size_t i, std::uint64_t n = 1) noexcept {
    if (i < N) slots_[offset_of(&(kProbe.*f)[i])].fetch_add(n, std::memory_order_relaxed);
  }
  [[nodiscard]] std::uint64_t load(Field f) const noexcept {
    return slots_[offset_of(&(kProbe.*f))].load(std::memory_order_relaxed);
  }

  [[nodiscard]] Stats snapshot() const noexcept {
    std::array<std::uint64_t, kCount> values{};
    for (std::size_t i = 0; i < kCount; ++i) values[i] = slots_[i].load(std::memory_order_relaxed);
    return std::bit_cast<Stats>(values);
  }

 private:
  static std::size_t offset_of(const std::uint64_t* member) noexcept {
    return static_cast<std::size_t>(reinterpret_cast<const unsigned char*>(member) -
                                    reinterpret_cast<const unsigned char*>(&kProbe)) /
           sizeof(std::uint64_t);
  }
  std::atomic<std::uint64_t>& slot(Field f) noexcept { return slots_[offset_of(&(kProbe.*f))]; }

  static constexpr Stats kProbe{};  // only its members' addresses are used
  std::array<std::atomic<std::uint64_t>, kCount> slots_{};
};

}  // namespace grasp::session
