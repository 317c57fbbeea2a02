#pragma once
// Fixed-size latency histogram, 1 µs buckets from 0 to max_us plus an overflow count.
// The buckets are allocated once in the constructor; record() is RT-safe (no allocation, O(1)).
// Percentiles are read after the fact (O(buckets)), not in the loop.

#include <cstdint>
#include <vector>

namespace grasp::app {

class LatencyHistogram {
 public:
  explicit LatencyHistogram(std::int64_t max_us = 10'000);

  void record(std::int64_t value_us) noexcept;  // negative values count as 0
  void reset() noexcept;

  [[nodiscard]] std::uint64_t count() const noexcept { return count_; }
  [[nodiscard]] std::uint64_t overflows() const noexcept { return overflow_; }
  [[nodiscard]] std::int64_t min_us() const noexcept { return count_ ? min_ : 0; }
  [[nodiscard]] std::int64_t max_us() const noexcept { return count_ ? max_ : 0; }
  [[nodiscard]] double mean_us() const noexcept {
    return count_ ? static_cast<double>(sum_) / static_cast<double>(count_) : 0.0;
  }
  // Smallest v with at least q·count samples <= v (q in [0,1]). In the overflow region the
  // exact maximum is returned, so p100 == max.
  [[nodiscard]] std::int64_t percentile_us(double q) const noexcept;
  [[nodiscard]] const std::vector<std::uint64_t>& buckets() const noexcept { return buckets_; }
  [[nodiscard]] std::int64_t range_us() const noexcept { return static_cast<std::int64_t>(buckets_.size()); }

 private:
  std::vector<std::uint64_t> buckets_;
  std::uint64_t overflow_ = 0;
  std::uint64_t count_ = 0;
  std::int64_t sum_ = 0;
  std::int64_t min_ = 0;
  std::int64_t max_ = 0;
};

// Percentile over a plain bucket array (used for cyclictest's parsed histogram too).
std::int64_t percentile_of(const std::vector<std::uint64_t>& buckets, std::uint64_t overflow, std::int64_t max_us,
                           double q) noexcept;

}  // namespace grasp::app
