// The recording vocabulary: base64 both ways, CompressedImage round trip, annotations in pixels.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "grasp/mcap/foxglove.hpp"

namespace grasp::mcap {
namespace {

std::vector<std::uint8_t> bytes_of(std::string_view s) { return {s.begin(), s.end()}; }

TEST(McapBase64, EncodesTheRfc4648Vectors) {
  EXPECT_EQ(base64_encode(bytes_of("")), "");
  EXPECT_EQ(base64_encode(bytes_of("f")), "Zg==");
  EXPECT_EQ(base64_encode(bytes_of("fo")), "Zm8=");
  EXPECT_EQ(base64_encode(bytes_of("foo")), "Zm9v");
  EXPECT_EQ(base64_encode(bytes_of("foobar")), "Zm9vYmFy");
}

TEST(McapBase64, DecodesWhatItEncodesForEveryLength) {
  std::vector<std::uint8_t> b;
  for (int n = 0; n < 40; ++n) {
    auto d = base64_decode(base64_encode(b));
    ASSERT_TRUE(d) << n;
    EXPECT_EQ(*d, b);
    b.push_back(static_cast<std::uint8_t>(n * 37 + 200));
  }
}

TEST(McapBase64, RejectsBadCharactersAndLengths) {
  EXPECT_FALSE(base64_decode("Zm9"));
  EXPECT_FALSE(base64_decode("Zm9*"));
}

TEST(McapFoxglove, CompressedImageRoundTripsWithItsTimestamp) {
  const std::vector<std::uint8_t> jpeg = {0xFF, 0xD8, 0x01, 0x02, 0xFF, 0xD9};
  const std::string j = compressed_image_json(1'700'000'000'123'456'789ULL, "shelf", jpeg);
  const auto parsed = nlohmann::json::parse(j);
  EXPECT_EQ(parsed["format"], "jpeg");
  EXPECT_EQ(parsed["timestamp"]["sec"], 1'700'000'000u);
  EXPECT_EQ(parsed["timestamp"]["nsec"], 123'456'789u);
  auto img = parse_compressed_image(bytes_of(j));
  ASSERT_TRUE(img) << img.error().describe();
  EXPECT_EQ(img->data, jpeg);
  EXPECT_EQ(img->frame_id, "shelf");
  EXPECT_EQ(img->timestamp_ns, 1'700'000'000'123'456'789ULL);
}

TEST(McapFoxglove, AnnotationsPutEachBoxInPixelsWithItsLabelAndLogit) {
  const std::vector<Detection> d = {{"blue cup", Box{0.5, 0.5, 0.2, 0.4}, 0.875}};
  const auto j = nlohmann::json::parse(image_annotations_json(0, d, 640, 480));
  ASSERT_EQ(j["points"].size(), 1u);
  EXPECT_EQ(j["points"][0]["type"], 2);
  EXPECT_DOUBLE_EQ(j["points"][0]["points"][0]["x"].get<double>(), 256.0);
  EXPECT_DOUBLE_EQ(j["points"][0]["points"][2]["y"].get<double>(), 336.0);
  EXPECT_EQ(j["texts"][0]["text"], "blue cup 0.88");
}

}  // namespace
}  // namespace grasp::mcap
