#include "grasp/image/jpeg.hpp"

#include <gtest/gtest.h>
#include <turbojpeg.h>

#include <cstdlib>
#include <random>

namespace grasp::image {
namespace {

RgbImage gradient(std::uint32_t w, std::uint32_t h) {
  RgbImage img;
  img.resize(w, h);
  for (std::uint32_t y = 0; y < h; ++y)
    for (std::uint32_t x = 0; x < w; ++x) {
      auto* p = img.pixel(x, y);
      p[0] = static_cast<std::uint8_t>(x * 255 / std::max(1U, w - 1));
      p[1] = static_cast<std::uint8_t>(y * 255 / std::max(1U, h - 1));
      p[2] = 128;
    }
  return img;
}

// Offset of the first byte after the SOS segment (the entropy-coded data), or 0.
std::size_t scan_data_offset(const std::vector<std::uint8_t>& jpg) {
  for (std::size_t i = 2; i + 3 < jpg.size(); ++i) {
    if (jpg[i] == 0xFF && jpg[i + 1] == 0xDA) return i + 2 + ((std::size_t{jpg[i + 2]} << 8) | jpg[i + 3]);
  }
  return 0;
}

std::vector<std::uint8_t> encode(const RgbImage& img, int flags = 0) {
  tjhandle tj = tjInitCompress();
  unsigned char* buf = nullptr;
  unsigned long size = 0;
  EXPECT_EQ(tjCompress2(tj, img.pixels.data(), static_cast<int>(img.width), 0, static_cast<int>(img.height), TJPF_RGB,
                        &buf, &size, TJSAMP_420, 90, flags),
            0);
  std::vector<std::uint8_t> out(buf, buf + size);
  tjFree(buf);
  tjDestroy(tj);
  return out;
}

TEST(JpegDecoder, RoundTripIsTheSamePictureWithinTheQuantisationError) {
  const auto src = gradient(64, 48);
  const auto jpg = encode_jpeg(src, 95).value();
  auto dec = JpegDecoder::create().value();
  RgbImage out;
  ASSERT_TRUE(dec.decode(jpg, out).ok());
  ASSERT_EQ(out.width, 64U);
  ASSERT_EQ(out.height, 48U);
  ASSERT_TRUE(out.valid());
  int max_err = 0;
  for (std::size_t i = 0; i < out.pixels.size(); ++i)
    max_err = std::max(max_err, std::abs(int(out.pixels[i]) - int(src.pixels[i])));
  EXPECT_LT(max_err, 24);  // lossy, but the same picture (R ramps in x, G in y)
  double sum_err = 0;
  for (std::size_t i = 0; i < out.pixels.size(); ++i) sum_err += std::abs(int(out.pixels[i]) - int(src.pixels[i]));
  EXPECT_LT(sum_err / static_cast<double>(out.pixels.size()), 3.0);  // a channel swap would be ~100
}

TEST(JpegDecoder, ReusesTheOutputBufferAcrossSameSizeFrames) {
  const auto jpg = encode_jpeg(gradient(64, 48)).value();
  auto dec = JpegDecoder::create().value();
  RgbImage out;
  ASSERT_TRUE(dec.decode(jpg, out).ok());
  const auto* data = out.pixels.data();
  ASSERT_TRUE(dec.decode(jpg, out).ok());
  EXPECT_EQ(out.pixels.data(), data);
}

TEST(JpegDecoder, OversizedDimensionsAreRefusedBeforeAllocating) {
  const auto jpg = encode_jpeg(gradient(200, 100)).value();
  DecodeLimits lim;
  lim.max_width = 199;
  auto dec = JpegDecoder::create(lim).value();
  RgbImage out;
  const auto st = dec.decode(jpg, out);
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.error().code, ErrorCode::kTooLarge);
  EXPECT_NE(st.error().message.find("JPEG: 200x100 exceeds the limit 199x4096"), std::string::npos)
      << st.error().message;
  EXPECT_EQ(out.pixels.capacity(), 0U);  // nothing was allocated
  DecodeLimits pix;
  pix.max_pixels = 200 * 100 - 1;
  auto dec2 = JpegDecoder::create(pix).value();
  EXPECT_EQ(dec2.decode(jpg, out).error().code, ErrorCode::kTooLarge);
  EXPECT_EQ(out.pixels.capacity(), 0U);
  DecodeLimits bytes;
  bytes.max_bytes = jpg.size() - 1;
  auto dec3 = JpegDecoder::create(bytes).value();
  const auto big = dec3.decode(jpg, out);
  EXPECT_EQ(big.error().code, ErrorCode::kTooLarge);
  EXPECT_NE(big.error().message.find("max_bytes"), std::string::npos);
}

TEST(JpegDecoder, HeaderClaimingAHugeSizeIsRefusedBeforeAllocating) {
  auto jpg = encode_jpeg(gradient(16, 16), 80).value();
  std::size_t sof = 0;
  for (std::size_t i = 2; i + 9 < jpg.size(); ++i) {
    if (jpg[i] == 0xFF && jpg[i + 1] == 0xC0) {
      sof = i;
      break;
    }
  }
  ASSERT_NE(sof, 0U) << "no baseline SOF0 marker";
  // SOF0: FF C0, length(2), precision(1), height(2), width(2): 60000 x 60000 in a 1 KB file.
  jpg[sof + 5] = 0xEA;
  jpg[sof + 6] = 0x60;
  jpg[sof + 7] = 0xEA;
  jpg[sof + 8] = 0x60;
  auto dec = JpegDecoder::create().value();
  RgbImage out;
  const auto st = dec.decode(jpg, out);
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.error().code, ErrorCode::kTooLarge);
  EXPECT_NE(st.error().message.find("60000x60000"), std::string::npos) << st.error().message;
  EXPECT_EQ(out.pixels.capacity(), 0U);
}

TEST(JpegDecoder, TruncatedFileIsANamedError) {
  auto jpg = encode_jpeg(gradient(128, 96)).value();
  jpg.resize(jpg.size() / 2);
  auto dec = JpegDecoder::create().value();
  RgbImage out;
  const auto st = dec.decode(jpg, out);
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.error().code, ErrorCode::kTruncated);
  EXPECT_NE(st.error().message.find("JPEG: truncated data"), std::string::npos) << st.error().message;
  // Cut inside the header: no frame header before the end.
  const std::vector<std::uint8_t> head(jpg.begin(), jpg.begin() + 20);
  EXPECT_EQ(dec.decode(head, out).error().code, ErrorCode::kTruncated);
}

TEST(JpegDecoder, CorruptHeaderIsANamedError) {
  auto jpg = encode_jpeg(gradient(64, 48)).value();
  std::size_t dht = 0;
  for (std::size_t i = 2; i + 4 < jpg.size(); ++i) {
    if (jpg[i] == 0xFF && jpg[i + 1] == 0xC4) {
      dht = i;
      break;
    }
  }
  ASSERT_NE(dht, 0U) << "no DHT segment";
  // The Huffman table's 16 code-length counts, all 0xFF: more codes than the table can hold.
  for (std::size_t k = dht + 5; k < dht + 21; ++k) jpg[k] = 0xFF;
  auto dec = JpegDecoder::create().value();
  RgbImage out;
  const auto st = dec.decode(jpg, out);
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(st.error().message.find("JPEG: corrupt"), std::string::npos) << st.error().message;
}

TEST(JpegDecoder, CorruptScanDataIsANamedError) {
  auto jpg = encode_jpeg(gradient(128, 96)).value();
  const std::size_t data = scan_data_offset(jpg);
  ASSERT_GT(data, 0U);
  ASSERT_LT(data + 64, jpg.size());
  // A marker where entropy-coded data belongs: libjpeg warns and the decoder stops.
  for (std::size_t k = data + 16; k < data + 64; k += 2) {
    jpg[k] = 0xFF;
    jpg[k + 1] = 0xD5;
  }
  auto dec = JpegDecoder::create().value();
  RgbImage out;
  const auto st = dec.decode(jpg, out);
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.error().code, ErrorCode::kInvalidArgument) << st.error().message;
  EXPECT_NE(st.error().message.find("JPEG: corrupt data"), std::string::npos) << st.error().message;
}

TEST(JpegDecoder, HeaderOnlyAndGarbageAreErrors) {
  auto dec = JpegDecoder::create().value();
  RgbImage out;
  EXPECT_FALSE(dec.decode({}, out).ok());
  const std::vector<std::uint8_t> garbage = {1, 2, 3, 4, 5, 6, 7, 8};
  EXPECT_EQ(dec.decode(garbage, out).error().code, ErrorCode::kBadMagic);
  const std::vector<std::uint8_t> soi_only = {0xFF, 0xD8, 0xFF, 0xD9};
  EXPECT_FALSE(dec.decode(soi_only, out).ok());
}

TEST(JpegDecoder, ProgressiveIsRefusedUnlessAllowed) {
  const auto jpg = encode(gradient(64, 48), TJFLAG_PROGRESSIVE);
  auto strict = JpegDecoder::create().value();
  RgbImage out;
  EXPECT_EQ(strict.decode(jpg, out).error().code, ErrorCode::kUnsupported);
  DecodeLimits lim;
  lim.allow_progressive = true;
  auto lax = JpegDecoder::create(lim).value();
  EXPECT_TRUE(lax.decode(jpg, out).ok());
  EXPECT_TRUE(lax.inspect(jpg)->progressive);
}

TEST(JpegDecoder, RandomCorruptionNeverCrashes) {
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

TEST(JpegDecoder, InvalidLimitsAreRejected) {
  DecodeLimits lim;
  lim.max_width = 0;
  EXPECT_FALSE(JpegDecoder::create(lim).ok());
}

}  // namespace
}  // namespace grasp::image
