#include "grasp/experiments/latency.hpp"

#include <vector>

#include <gtest/gtest.h>

#include "grasp/experiments/stats.hpp"

namespace grasp::experiments {
namespace {

// Drive the pipeline like the episode loop does: 50 Hz ticks, capture when due.
std::vector<Ticket> run(const LatencyConfig& cfg, std::int64_t duration_us, std::uint64_t seed = 3) {
  HostPipeline p(cfg, seed);
  std::vector<Ticket> out;
  for (std::int64_t t = 20'000; t < duration_us; t += 20'000) {
    if (p.capture_due(t)) out.push_back(p.on_capture(t, 4.0));
  }
  return out;
}

TEST(HostPipeline, PaperProfileReproducesTheTableIIFullSystemLatencies) {
  const auto tickets = run(paper_latency(), 3'000'000'000LL);
  ASSERT_GT(tickets.size(), 500u);
  std::vector<double> rtt, inf;
  for (const auto& t : tickets) {
    rtt.push_back(t.round_trip_ms() / 1000.0);
    inf.push_back(t.inference_ms / 1000.0);
  }
  // Paper, Table II full system: network (round trip incl. inference) 3.54 s, inference p95 3.44 s.
  EXPECT_NEAR(mean(rtt), 3.54, 0.08);
  EXPECT_NEAR(percentile(inf, 0.95), 3.44, 0.06);
}

TEST(HostPipeline, HostTakesOnlyTheNewestFrameSoFramesAreSpacedByInference) {
  const auto tickets = run(paper_latency(), 120'000'000LL);
  ASSERT_GT(tickets.size(), 10u);
  for (std::size_t i = 1; i < tickets.size(); ++i) {
    // One frame per inference: the host never works on two at once...
    EXPECT_GE(tickets[i].pick_us,
              tickets[i - 1].pick_us + static_cast<std::int64_t>(tickets[i - 1].inference_ms * 1000) - 1);
    // ...and the frame it takes is captured before it becomes free (the newest that arrived).
    EXPECT_LE(tickets[i].capture_us, tickets[i].pick_us);
    EXPECT_GT(tickets[i].reply_us, tickets[i].capture_us);
  }
}

TEST(HostPipeline, ZeroProfileRepliesAtCaptureAndFollowsTheCameraRate) {
  const auto tickets = run(zero_latency(), 2'000'000LL);
  ASSERT_GT(tickets.size(), 40u);
  for (const auto& t : tickets) EXPECT_EQ(t.reply_us, t.capture_us);
}

TEST(HostPipeline, MeasuredProfileUsesTheMeasuredInferenceTime) {
  const auto tickets = run(lan_latency(), 1'000'000LL);
  ASSERT_FALSE(tickets.empty());
  for (const auto& t : tickets) EXPECT_DOUBLE_EQ(t.inference_ms, 4.0);
}

TEST(HostPipeline, SameSeedSameTimingDifferentSeedDifferent) {
  const auto a = run(paper_latency(), 60'000'000LL, 9);
  const auto b = run(paper_latency(), 60'000'000LL, 9);
  const auto c = run(paper_latency(), 60'000'000LL, 10);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i].reply_us, b[i].reply_us);
  bool differs = a.size() != c.size();
  for (std::size_t i = 0; !differs && i < a.size(); ++i) differs = a[i].reply_us != c[i].reply_us;
  EXPECT_TRUE(differs);
}

TEST(LatencyProfile, UnknownNameIsAnErrorNamingTheChoices) {
  auto r = latency_profile("wifi");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("paper, lan, zero"), std::string::npos);
}

TEST(Stats, PercentileInterpolatesAndMeanOfEmptyIsZero) {
  const std::vector<double> v{1, 2, 3, 4, 5};
  EXPECT_DOUBLE_EQ(percentile(v, 0.5), 3.0);
  EXPECT_DOUBLE_EQ(percentile(v, 0.95), 4.8);
  EXPECT_DOUBLE_EQ(mean(std::vector<double>{}), 0.0);
}

}  // namespace
}  // namespace grasp::experiments
