#include "grasp/perception/jpeg.hpp"

#include <gtest/gtest.h>
#include <turbojpeg.h>

#include <cstdlib>
#include <random>

namespace grasp::perception {
namespace {

RgbImage gradient(int w, int h) {
  RgbImage img;
  img.resize(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      auto* p = img.pixels.data() + (static_cast<std::size_t>(y) * w + x) * 3;
      p[0] = static_cast<std::uint8_t>(x * 255 / std::max(1, w - 1));
      p[1] = static_cast<std::uint8_t>(y * 255 / std::max(1, h - 1));
      p[2] = 128;
    }
  return img;
}

std::vector<std::uint8_t> encode(const RgbImage& img, int flags = 0) {
  tjhandle tj = tjInitCompress();
  unsigned char* buf = nullptr;
  unsigned long size = 0;
  EXPECT_EQ(tjCompress2(tj, img.pixels.data(), img.width, 0, img.height, TJPF_RGB, &buf, &size, TJSAMP_420, 90, flags),
            0);
  std::vector<std::uint8_t> out(buf, buf + size);
  tjFree(buf);
  tjDestroy(tj);
  return out;
}

TEST(Jpeg, DecodesWhatWasEncoded) {
  const auto src = gradient(64, 48);
  const auto jpg = encode_jpeg(src, 95).value();
  auto dec = JpegDecoder::create().value();
  RgbImage out;
  ASSERT_TRUE(dec.decode(jpg, out).ok());
  ASSERT_EQ(out.width, 64);
  ASSERT_EQ(out.height, 48);
  ASSERT_TRUE(out.valid());
  int max_err = 0;
  for (std::size_t i = 0; i < out.pixels.size(); ++i)
    max_err = std::max(max_err, std::abs(int(out.pixels[i]) - int(src.pixels[i])));
  EXPECT_LT(max_err, 24);  // lossy, but the same picture (R ramps in x, G in y)
}

TEST(Jpeg, ReusesTheOutputBufferAcrossSameSizeFrames) {
  const auto jpg = encode_jpeg(gradient(64, 48)).value();
  auto dec = JpegDecoder::create().value();
  RgbImage out;
  ASSERT_TRUE(dec.decode(jpg, out).ok());
  const auto* data = out.pixels.data();
  ASSERT_TRUE(dec.decode(jpg, out).ok());
  EXPECT_EQ(out.pixels.data(), data);
}

TEST(Jpeg, OversizedDimensionsAreRejectedBeforeAllocating) {
  const auto jpg = encode_jpeg(gradient(200, 100)).value();
  JpegLimits lim;
  lim.max_width = 199;
  auto dec = JpegDecoder::create(lim).value();
  RgbImage out;
  const auto st = dec.decode(jpg, out);
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.error().code, ErrorCode::kTooLarge);
  EXPECT_NE(st.error().message.find("200x100"), std::string::npos);
  EXPECT_EQ(out.pixels.capacity(), 0U);  // nothing was allocated
  JpegLimits pix;
  pix.max_pixels = 200 * 100 - 1;
  auto dec2 = JpegDecoder::create(pix).value();
  EXPECT_EQ(dec2.decode(jpg, out).error().code, ErrorCode::kTooLarge);
}

TEST(Jpeg, TruncatedFileIsAnError) {
  auto jpg = encode_jpeg(gradient(128, 96)).value();
  jpg.resize(jpg.size() / 2);
  auto dec = JpegDecoder::create().value();
  RgbImage out;
  const auto st = dec.decode(jpg, out);
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.error().code, ErrorCode::kTruncated);
}

TEST(Jpeg, HeaderOnlyAndGarbageAreErrors) {
  auto dec = JpegDecoder::create().value();
  RgbImage out;
  EXPECT_FALSE(dec.decode({}, out).ok());
  const std::vector<std::uint8_t> garbage = {1, 2, 3, 4, 5, 6, 7, 8};
  EXPECT_EQ(dec.decode(garbage, out).error().code, ErrorCode::kBadMagic);
  const std::vector<std::uint8_t> soi_only = {0xFF, 0xD8, 0xFF, 0xD9};
  EXPECT_FALSE(dec.decode(soi_only, out).ok());
}

TEST(Jpeg, ProgressiveIsRefusedUnlessAllowed) {
  const auto jpg = encode(gradient(64, 48), TJFLAG_PROGRESSIVE);
  auto strict = JpegDecoder::create().value();
  RgbImage out;
  EXPECT_EQ(strict.decode(jpg, out).error().code, ErrorCode::kUnsupported);
  JpegLimits lim;
  lim.allow_progressive = true;
  auto lax = JpegDecoder::create(lim).value();
  EXPECT_TRUE(lax.decode(jpg, out).ok());
  EXPECT_TRUE(lax.inspect(jpg)->progressive);
}

TEST(Jpeg, RandomCorruptionNeverCrashes) {
  const auto good = encode_jpeg(gradient(96, 64)).value();
  auto dec = JpegDecoder::create().value();
  RgbImage out;
  std::mt19937 rng(7);
  int errors = 0;
  for (int i = 0; i < 300; ++i) {
    auto bad = good;
    const int flips = 1 + static_cast<int>(rng() % 8);
    for (int k = 0; k < flips; ++k) bad[rng() % bad.size()] = static_cast<std::uint8_t>(rng());
    if (rng() % 3 == 0) bad.resize(rng() % bad.size());
    const auto st = dec.decode(bad, out);
    if (!st.ok())
      ++errors;
    else
      EXPECT_TRUE(out.valid());
  }
  EXPECT_GT(errors, 0);
}

TEST(Jpeg, InvalidLimitsAreRejected) {
  JpegLimits lim;
  lim.max_width = 0;
  EXPECT_FALSE(JpegDecoder::create(lim).ok());
}

}  // namespace
}  // namespace grasp::perception
