#include <gtest/gtest.h>

#include "grasp/app/histogram.hpp"

using grasp::app::LatencyHistogram;

TEST(LatencyHistogram, PercentilesOfAUniformRamp) {
  LatencyHistogram h(1000);
  for (int v = 1; v <= 100; ++v) h.record(v);  // 1..100 µs, one each
  EXPECT_EQ(h.count(), 100u);
  EXPECT_EQ(h.min_us(), 1);
  EXPECT_EQ(h.max_us(), 100);
  EXPECT_DOUBLE_EQ(h.mean_us(), 50.5);
  EXPECT_EQ(h.percentile_us(0.50), 50);
  EXPECT_EQ(h.percentile_us(0.99), 99);
  EXPECT_EQ(h.percentile_us(1.0), 100);
}

TEST(LatencyHistogram, OverflowsCountAndReportTheExactMax) {
  LatencyHistogram h(100);
  for (int i = 0; i < 98; ++i) h.record(10);
  h.record(5000);
  h.record(7000);
  EXPECT_EQ(h.overflows(), 2u);
  EXPECT_EQ(h.max_us(), 7000);
  EXPECT_EQ(h.percentile_us(0.5), 10);
  EXPECT_EQ(h.percentile_us(0.999), 7000);  // beyond the buckets: the true max, not the range
}

TEST(LatencyHistogram, NegativeValuesCountAsZeroAndResetClears) {
  LatencyHistogram h(100);
  h.record(-5);
  EXPECT_EQ(h.min_us(), 0);
  EXPECT_EQ(h.buckets()[0], 1u);
  h.reset();
  EXPECT_EQ(h.count(), 0u);
  EXPECT_EQ(h.percentile_us(0.99), 0);
}
