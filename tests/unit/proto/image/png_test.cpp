// libpng through grasp::image: round trips, layouts, and the size bound read from the header.
#include "grasp/image/png.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace grasp::image {
namespace {

RgbImage gradient(std::uint32_t w, std::uint32_t h) {
  RgbImage img;
  img.resize(w, h);
  for (std::uint32_t y = 0; y < h; ++y) {
    for (std::uint32_t x = 0; x < w; ++x) {
      std::uint8_t* p = img.pixel(x, y);
      p[0] = static_cast<std::uint8_t>(x * 7);
      p[1] = static_cast<std::uint8_t>(y * 5);
      p[2] = static_cast<std::uint8_t>((x * y) & 0xFF);
    }
  }
  return img;
}

std::uint32_t crc32(const std::uint8_t* p, std::size_t n) {
  std::uint32_t c = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < n; ++i) {
    c ^= p[i];
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
  }
  return ~c;
}

void put_be32(std::uint8_t* p, std::uint32_t v) {
  p[0] = static_cast<std::uint8_t>(v >> 24);
  p[1] = static_cast<std::uint8_t>(v >> 16);
  p[2] = static_cast<std::uint8_t>(v >> 8);
  p[3] = static_cast<std::uint8_t>(v);
}

TEST(Png, RoundTripKeepsRgbPixelsExactly) {
  const RgbImage img = gradient(37, 23);
  auto png = encode_png(ImageView::of(img));
  ASSERT_TRUE(png.ok()) << png.error().describe();
  RgbImage back;
  ASSERT_TRUE(decode_png(*png, {}, back).ok());
  ASSERT_EQ(back.width, 37U);
  ASSERT_EQ(back.height, 23U);
  EXPECT_EQ(back.pixels, img.pixels);
}

TEST(Png, BgrInputIsStoredAsRgb) {
  const RgbImage img = gradient(9, 5);
  std::vector<std::uint8_t> bgr(img.pixels.size());
  for (std::size_t i = 0; i < bgr.size(); i += 3) {
    bgr[i] = img.pixels[i + 2];
    bgr[i + 1] = img.pixels[i + 1];
    bgr[i + 2] = img.pixels[i];
  }
  auto png = encode_png(ImageView::packed(PixelLayout::kBgr8, bgr.data(), 9, 5));
  ASSERT_TRUE(png.ok());
  RgbImage back;
  ASSERT_TRUE(decode_png(*png, {}, back).ok());
  EXPECT_EQ(back.pixels, img.pixels);
}

TEST(Png, PaddedRowsAreReadWithTheirStride) {
  const RgbImage img = gradient(10, 4);
  constexpr std::uint32_t kStride = 10 * 3 + 6;
  std::vector<std::uint8_t> padded(std::size_t{kStride} * 4, 0xEE);
  for (std::uint32_t y = 0; y < 4; ++y) std::copy_n(img.pixel(0, y), 30, &padded[std::size_t{y} * kStride]);
  auto png = encode_png(ImageView::packed(PixelLayout::kRgb8, padded.data(), 10, 4, kStride));
  ASSERT_TRUE(png.ok()) << png.error().describe();
  RgbImage back;
  ASSERT_TRUE(decode_png(*png, {}, back).ok());
  EXPECT_EQ(back.pixels, img.pixels);
  EXPECT_FALSE(encode_png(ImageView::packed(PixelLayout::kRgb8, padded.data(), 10, 4, 29)).ok());
}

TEST(Png, GreyDecodesToEqualChannels) {
  std::vector<std::uint8_t> grey(std::size_t{12} * 10);
  for (std::size_t i = 0; i < grey.size(); ++i) grey[i] = static_cast<std::uint8_t>(i * 3);
  auto png = encode_png(ImageView::packed(PixelLayout::kGray8, grey.data(), 12, 10));
  ASSERT_TRUE(png.ok()) << png.error().describe();
  RgbImage back;
  ASSERT_TRUE(decode_png(*png, {}, back).ok());
  for (std::size_t i = 0; i < grey.size(); ++i) {
    ASSERT_EQ(back.pixels[3 * i], grey[i]);
    ASSERT_EQ(back.pixels[3 * i + 1], grey[i]);
    ASSERT_EQ(back.pixels[3 * i + 2], grey[i]);
  }
}

TEST(Png, AlphaIsComposedOverBlackEvenIntoAReusedBuffer) {
  std::vector<std::uint8_t> bgra(std::size_t{4} * 4 * 4);
  for (std::size_t i = 0; i < bgra.size(); i += 4) {
    bgra[i] = 10;
    bgra[i + 1] = 200;
    bgra[i + 2] = 30;
    bgra[i + 3] = 255;
  }
  bgra[0] = bgra[1] = bgra[2] = 250;
  bgra[3] = 0;  // pixel (0, 0) fully transparent
  auto png = encode_png(ImageView::packed(PixelLayout::kBgra8, bgra.data(), 4, 4));
  ASSERT_TRUE(png.ok()) << png.error().describe();
  RgbImage back;
  back.resize(4, 4);
  std::fill(back.pixels.begin(), back.pixels.end(), 0x77);  // what a previous frame left behind
  ASSERT_TRUE(decode_png(*png, {}, back).ok());
  EXPECT_EQ(back.pixel(0, 0)[0], 0);
  EXPECT_EQ(back.pixel(0, 0)[1], 0);
  EXPECT_EQ(back.pixel(0, 0)[2], 0);
  EXPECT_EQ(back.pixel(3, 2)[0], 30);  // R
  EXPECT_EQ(back.pixel(3, 2)[1], 200);
  EXPECT_EQ(back.pixel(3, 2)[2], 10);  // B
}

TEST(Png, HeaderAboveTheSizeLimitIsRefusedBeforeAllocating) {
  auto png = encode_png(ImageView::of(gradient(16, 16)));
  ASSERT_TRUE(png.ok());
  std::vector<std::uint8_t> bytes = *png;
  // IHDR: 8-byte signature, 4-byte length, "IHDR", width, height, ... then the CRC over type+data.
  ASSERT_EQ(std::string(bytes.begin() + 12, bytes.begin() + 16), "IHDR");
  put_be32(&bytes[16], 60000);
  put_be32(&bytes[20], 60000);
  put_be32(&bytes[29], crc32(&bytes[12], 17));
  RgbImage out;
  const auto st = decode_png(bytes, {}, out);
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.error().code, ErrorCode::kTooLarge);
  EXPECT_NE(st.error().message.find("PNG: 60000x60000 exceeds the limit"), std::string::npos) << st.error().message;
  EXPECT_EQ(out.pixels.capacity(), 0U);
  DecodeLimits small;
  small.max_pixels = 16 * 16 - 1;
  EXPECT_EQ(decode_png(*png, small, out).error().code, ErrorCode::kTooLarge);
  EXPECT_EQ(out.pixels.capacity(), 0U);
}

TEST(Png, TruncatedOrCorruptDataIsAnError) {
  auto png = encode_png(ImageView::of(gradient(64, 64)));
  ASSERT_TRUE(png.ok());
  const std::vector<std::uint8_t> cut(png->begin(), png->begin() + static_cast<std::ptrdiff_t>(png->size() / 2));
  RgbImage out;
  const auto st = decode_png(cut, {}, out);
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(st.error().message.find("PNG: corrupt"), std::string::npos) << st.error().message;
  const std::vector<std::uint8_t> garbage = {0x89, 'P', 'N', 'G', 1, 2, 3, 4, 5, 6};
  EXPECT_EQ(decode_png(garbage, {}, out).error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(decode_png({}, {}, out).error().code, ErrorCode::kTruncated);
}

TEST(Png, LayoutsPngCannotHoldAreRejected) {
  EXPECT_EQ(encode_png(ImageView{}).error().code, ErrorCode::kInvalidArgument);
  const std::vector<std::uint8_t> y(std::size_t{16} * 16), uv(std::size_t{8} * 8);
  ImageView i420;
  i420.layout = PixelLayout::kI420;
  i420.width = 16;
  i420.height = 16;
  i420.planes = {y.data(), uv.data(), uv.data()};
  i420.strides_bytes = {16, 8, 8};
  EXPECT_EQ(encode_png(i420).error().code, ErrorCode::kUnsupported);
}

}  // namespace
}  // namespace grasp::image
