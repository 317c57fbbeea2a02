// The fast Detections codec against the nlohmann DOM reference (grasp/proto/detail/detections_json.hpp):
// the same bytes out, and the same verdict and values in, over random and mutated payloads.
#include "grasp/proto/detail/detections_json.hpp"

#include <cmath>
#include <limits>
#include <random>
#include <string>

#include <gtest/gtest.h>

namespace grasp::proto {
namespace {

const std::vector<std::string> kLabels = {
    "red objects", "blue cup",      "a\"quoted\" one",        "back\\slash",         "tab\there",
    "\001ctrl",    "ünïcödé grüße", "\xff\xfe invalid utf-8", std::string(128, 'x'), "metal things"};

double random_value(std::mt19937& rng, bool finite_unit) {
  std::uniform_int_distribution<int> kind(0, finite_unit ? 5 : 11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  switch (kind(rng)) {
    case 0:
      return 0.0;
    case 1:
      return 1.0;
    case 2:
      return 1e-7;
    case 3:
      return 1.0 / 3.0;
    case 4:
      return 0.5;
    case 5:
      return u(rng);
    case 6:
      return std::numeric_limits<double>::quiet_NaN();
    case 7:
      return -0.0;
    case 8:
      return 2.5;
    case 9:
      return 1e300;
    case 10:
      return -u(rng);
    default:
      return std::numeric_limits<double>::infinity();
  }
}

DetectionsMsg random_message(std::mt19937& rng, bool finite_unit) {
  DetectionsMsg m;
  m.frame_sequence = static_cast<std::uint32_t>(rng());
  if (rng() % 7 == 0) m.frame_sequence = std::numeric_limits<std::uint32_t>::max();
  m.camera = rng() % 2 ? CameraId::kShelf : CameraId::kEffector;
  const std::size_t n = rng() % 6;
  for (std::size_t i = 0; i < n; ++i) {
    Detection d;
    d.label = kLabels[rng() % kLabels.size()];
    d.box = Box{random_value(rng, finite_unit), random_value(rng, finite_unit), random_value(rng, finite_unit),
                random_value(rng, finite_unit)};
    d.logit = random_value(rng, finite_unit);
    m.detections.push_back(std::move(d));
  }
  m.goal_similarity = random_value(rng, finite_unit);
  m.timings = HostTimings{rng(), rng() % 100'000, static_cast<std::uint64_t>(rng()) << 32 | rng(),
                          rng() % 3 ? 120u : std::numeric_limits<std::uint64_t>::max()};
  return m;
}

// Labels the DOM encoder cannot write back as they were (invalid UTF-8 is replaced).
bool labels_round_trip(const DetectionsMsg& m) {
  for (const auto& d : m.detections) {
    if (d.label.find('\xff') != std::string::npos) return false;
  }
  return true;
}

TEST(DetectionsJson, FastEncoderWritesTheDomEncodersExactBytes) {
  std::mt19937 rng(7);
  for (int i = 0; i < 3000; ++i) {
    const DetectionsMsg m = random_message(rng, /*finite_unit=*/i % 2 == 0);
    const auto fast = detail::encode_detections_fast(m);
    const auto dom = detail::encode_detections_dom(m);
    ASSERT_EQ(std::string(fast.begin(), fast.end()), std::string(dom.begin(), dom.end())) << "message " << i;
  }
}

TEST(DetectionsJson, FastParserReadsEveryValidMessageAsTheDomParserDoes) {
  std::mt19937 rng(11);
  int checked = 0;
  for (int i = 0; i < 2000; ++i) {
    const DetectionsMsg m = random_message(rng, /*finite_unit=*/true);
    if (!labels_round_trip(m)) continue;
    const auto payload = detail::encode_detections_dom(m);
    DetectionsMsg fast;
    ASSERT_TRUE(detail::parse_detections_fast(payload, fast)) << std::string(payload.begin(), payload.end());
    const auto dom = detail::parse_detections_dom(payload);
    ASSERT_TRUE(dom.ok()) << dom.error().describe();
    EXPECT_EQ(fast, dom.value());
    EXPECT_EQ(fast, m);
    ++checked;
  }
  EXPECT_GT(checked, 1000);
}

// Random edits of valid and invalid payloads: whenever the fast parser accepts, the DOM parser
// accepts with the same values; parse_detections always gives the DOM parser's verdict and message.
TEST(DetectionsJson, OnMutatedPayloadsTheFastParserNeverDisagreesWithTheDom) {
  std::mt19937 rng(13);
  const std::vector<std::string> edits = {" ",
                                          "\n",
                                          ",",
                                          "\"",
                                          "{",
                                          "}",
                                          "[",
                                          "]",
                                          "0",
                                          "-1",
                                          "1.5",
                                          "null",
                                          "true",
                                          "\"x\":1,",
                                          "\"label\":\"y\",",
                                          "\"frame_sequence\":2,",
                                          "1e2",
                                          "\\u0041"};
  int fast_accepts = 0, dom_accepts = 0;
  for (int i = 0; i < 6000; ++i) {
    const DetectionsMsg m = random_message(rng, /*finite_unit=*/i % 3 != 0);
    auto text = [&] {
      const auto p = detail::encode_detections_dom(m);
      return std::string(p.begin(), p.end());
    }();
    const std::size_t pos = rng() % (text.size() + 1);
    switch (rng() % 4) {
      case 0:
        text.resize(pos);
        break;  // truncated
      case 1:
        if (pos < text.size()) text[pos] = static_cast<char>(rng());
        break;  // one byte changed
      case 2:
        text.insert(pos, edits[rng() % edits.size()]);
        break;  // something inserted
      default:
        if (pos < text.size()) text.erase(pos, 1 + rng() % 8);
        break;  // some bytes cut
    }
    const std::vector<std::uint8_t> payload(text.begin(), text.end());
    DetectionsMsg fast;
    const bool fast_ok = detail::parse_detections_fast(payload, fast);
    const auto dom = detail::parse_detections_dom(payload);
    const auto full = parse_detections(payload);
    if (fast_ok) {
      ++fast_accepts;
      ASSERT_TRUE(dom.ok()) << text << " -> " << dom.error().describe();
      ASSERT_EQ(fast, dom.value()) << text;
    }
    if (dom.ok()) ++dom_accepts;
    ASSERT_EQ(full.ok(), dom.ok()) << text;
    if (!dom.ok()) {
      EXPECT_EQ(full.error().describe(), dom.error().describe()) << text;
    }
  }
  // Both outcomes are exercised (a space or a changed digit keeps a payload valid).
  EXPECT_GT(fast_accepts, 100);
  EXPECT_GT(dom_accepts, fast_accepts / 2);
}

TEST(DetectionsJson, FastParserDeclinesWhatOnlyTheDomParserCanExplain) {
  const DetectionsMsg m{};
  auto with = [&](const std::string& from, const std::string& to) {
    const auto p = detail::encode_detections_dom(m);
    std::string t(p.begin(), p.end());
    const auto at = t.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    t.replace(at, from.size(), to);
    return std::vector<std::uint8_t>(t.begin(), t.end());
  };
  DetectionsMsg out;
  // An unknown key is ignored by the DOM parser: the fast one declines and the result is the same.
  const auto unknown = with("{\"camera\"", "{\"extra\":[1,{\"a\":2}],\"camera\"");
  EXPECT_FALSE(detail::parse_detections_fast(unknown, out));
  ASSERT_TRUE(parse_detections(unknown).ok());
  // A repeated key: the DOM keeps the last one.
  const auto repeated = with("\"frame_sequence\":0", "\"frame_sequence\":5,\"frame_sequence\":6");
  EXPECT_FALSE(detail::parse_detections_fast(repeated, out));
  ASSERT_TRUE(parse_detections(repeated).ok());
  EXPECT_EQ(parse_detections(repeated).value().frame_sequence, 6u);
  // Out of range and wrong types get the DOM parser's messages.
  EXPECT_EQ(parse_detections(with("\"goal_similarity\":0.0", "\"goal_similarity\":1.5")).error().message,
            "goal_similarity: must be in [0,1], got 1.5");
  EXPECT_EQ(parse_detections(with("\"frame_sequence\":0", "\"frame_sequence\":1.0")).error().message,
            "frame_sequence: must be an unsigned integer");
}

}  // namespace
}  // namespace grasp::proto
