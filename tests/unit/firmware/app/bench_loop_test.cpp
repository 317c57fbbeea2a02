#include <gtest/gtest.h>

#include <string>

#include "grasp/app/bench_loop.hpp"
#include "grasp/image/file.hpp"
#include "grasp/testing/temp_dir.hpp"

using namespace grasp::app;

namespace {
// cyclictest -q -h N output for a known distribution: 90 samples at 10 µs, 9 at 50, 1 at 300.
std::string cyclictest_text(int overflows) {
  std::string s = "# /dev/cpu_dma_latency set to 0us\n# Histogram\n";
  for (int i = 0; i < 400; ++i) {
    const int c = i == 10 ? 90 : i == 50 ? 9 : i == 300 ? 1 : 0;
    char line[32];
    std::snprintf(line, sizeof line, "%06d %06d\n", i, c);
    s += line;
  }
  s += "# Total: 000000100\n# Min Latencies: 00010\n# Avg Latencies: 00017\n# Max Latencies: 00800\n";
  s += "# Histogram Overflows: " + std::to_string(overflows) + "\n# Histogram Overflow at cycle number:\n# Thread 0:\n";
  return s;
}
}  // namespace

TEST(Cyclictest, HistogramOutputIsParsedIntoPercentiles) {
  auto r = parse_cyclictest_histogram(cyclictest_text(0));
  ASSERT_TRUE(r.ok()) << r.error().message;
  const auto s = r->summary();
  EXPECT_EQ(s.samples, 100u);
  EXPECT_EQ(s.min_us, 10);
  EXPECT_EQ(s.max_us, 800);
  EXPECT_EQ(s.p50_us, 10);
  EXPECT_EQ(s.p99_us, 50);
  EXPECT_EQ(s.p999_us, 300);
}

TEST(Cyclictest, OverflowsPushHighPercentilesToTheMax) {
  auto r = parse_cyclictest_histogram(cyclictest_text(50));
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->summary().samples, 150u);
  EXPECT_EQ(r->summary().p99_us, 800);
}

TEST(Cyclictest, OutputWithoutAHistogramIsAnError) {
  auto r = parse_cyclictest_histogram("T: 0 ( 1234) P:80 I:1000 C: 1000 Min: 3 Act: 5 Avg: 6 Max: 40\n");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("no histogram"), std::string::npos);
}

TEST(BenchLoop, HistogramPngIsWrittenAndDecodable) {
  grasp::testing::TempDir d;
  std::vector<std::uint64_t> a(1000, 0), b(1000, 0);
  a[40] = 1000;
  a[300] = 3;
  b[35] = 900;
  const auto file = d.path() / "h.png";
  ASSERT_TRUE(write_histogram_png(file, a, b, 500).ok());
  auto img = grasp::image::read_image_file(file, {});
  ASSERT_TRUE(img.ok()) << img.error().message;
  EXPECT_EQ(img->width, 900u);
  // Some pixels are the grasp-fw blue, some the cyclictest orange.
  bool blue = false, orange = false;
  for (std::size_t i = 0; i < img->pixels.size(); i += 3) {
    blue |= img->pixels[i] == 31 && img->pixels[i + 1] == 119 && img->pixels[i + 2] == 180;
    orange |= img->pixels[i] == 255 && img->pixels[i + 1] == 127 && img->pixels[i + 2] == 14;
  }
  EXPECT_TRUE(blue);
  EXPECT_TRUE(orange);
}

TEST(BenchLoop, RejectsOutOfRangeOptionsBeforeRunning) {
  BenchLoopOptions o;
  o.rate_hz = 5000;
  auto r = run_bench_loop(o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("loop.rate_hz"), std::string::npos);
}
