#include "grasp/app/histogram.hpp"

#include <algorithm>
#include <cmath>

namespace grasp::app {

LatencyHistogram::LatencyHistogram(std::int64_t max_us)
    : buckets_(static_cast<std::size_t>(std::max<std::int64_t>(max_us, 1)), 0) {}

void LatencyHistogram::record(std::int64_t value_us) noexcept {
  if (value_us < 0) value_us = 0;
  if (value_us < static_cast<std::int64_t>(buckets_.size())) {
    ++buckets_[static_cast<std::size_t>(value_us)];
  } else {
    ++overflow_;
  }
  if (count_ == 0 || value_us < min_) min_ = value_us;
  if (count_ == 0 || value_us > max_) max_ = value_us;
  sum_ += value_us;
  ++count_;
}

void LatencyHistogram::reset() noexcept {
  std::fill(buckets_.begin(), buckets_.end(), 0);
  overflow_ = count_ = 0;
  sum_ = min_ = max_ = 0;
}

std::int64_t percentile_of(const std::vector<std::uint64_t>& buckets, std::uint64_t overflow, std::int64_t max_us,
                           double q) noexcept {
  std::uint64_t total = overflow;
  for (const auto c : buckets) total += c;
  if (total == 0) return 0;
  q = std::clamp(q, 0.0, 1.0);
  const auto need = std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(total))));
  std::uint64_t cum = 0;
  for (std::size_t i = 0; i < buckets.size(); ++i) {
    cum += buckets[i];
    if (cum >= need) return static_cast<std::int64_t>(i);
  }
  return max_us;
}

std::int64_t LatencyHistogram::percentile_us(double q) const noexcept {
  return std::min(percentile_of(buckets_, overflow_, max_us(), q), max_us());
}

}  // namespace grasp::app
