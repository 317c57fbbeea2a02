#include <gtest/gtest.h>
#include <turbojpeg.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>
#include <vector>

#include "grasp/image/jpeg.hpp"

// Count every C++ heap allocation in this binary (the encoder's own code is C++).
namespace {
std::atomic<std::uint64_t> g_news{0};
}
void* operator new(std::size_t n) {
  g_news.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

using namespace grasp::image;
using grasp::ErrorCode;

namespace {

constexpr std::uint32_t kW = 320, kH = 240;

std::vector<std::uint8_t> test_rgb() {
  std::vector<std::uint8_t> rgb(std::size_t{kW} * kH * 3);
  for (std::uint32_t y = 0; y < kH; ++y) {
    for (std::uint32_t x = 0; x < kW; ++x) {
      std::uint8_t* p = &rgb[(std::size_t{y} * kW + x) * 3];
      p[0] = static_cast<std::uint8_t>(x * 255 / kW);
      p[1] = static_cast<std::uint8_t>(y * 255 / kH);
      p[2] = static_cast<std::uint8_t>(128 + 100 * std::sin(x * 0.05) * std::cos(y * 0.05));
    }
  }
  return rgb;
}

double psnr(const std::uint8_t* a, const std::uint8_t* b, std::size_t n) {
  double se = 0;
  for (std::size_t i = 0; i < n; ++i) se += (double(a[i]) - b[i]) * (double(a[i]) - b[i]);
  const double mse = se / static_cast<double>(n);
  return mse == 0 ? 99.0 : 10.0 * std::log10(255.0 * 255.0 / mse);
}

std::vector<std::uint8_t> decode_rgb(std::span<const std::uint8_t> jpeg, int& w, int& h) {
  tjhandle d = tjInitDecompress();
  int ss = 0, cs = 0;
  tjDecompressHeader3(d, jpeg.data(), jpeg.size(), &w, &h, &ss, &cs);
  std::vector<std::uint8_t> out(static_cast<std::size_t>(w) * h * 3);
  tjDecompress2(d, jpeg.data(), jpeg.size(), out.data(), w, w * 3, h, TJPF_RGB, 0);
  tjDestroy(d);
  return out;
}

ImageView rgb_view(const std::vector<std::uint8_t>& rgb, PixelLayout layout = PixelLayout::kRgb8) {
  return ImageView::packed(layout, rgb.data(), kW, kH, kW * 3);
}

}  // namespace

TEST(JpegEncoder, RgbRoundTripKeepsQuality) {
  auto enc = JpegEncoder::create(90);
  ASSERT_TRUE(enc.ok());
  const auto rgb = test_rgb();
  auto jpeg = (*enc)->encode(rgb_view(rgb));
  ASSERT_TRUE(jpeg.ok()) << jpeg.error().message;
  int w = 0, h = 0;
  const auto back = decode_rgb(*jpeg, w, h);
  EXPECT_EQ(w, static_cast<int>(kW));
  EXPECT_EQ(h, static_cast<int>(kH));
  EXPECT_GT(psnr(rgb.data(), back.data(), rgb.size()), 30.0);
  EXPECT_LT(jpeg->size(), rgb.size() / 4);  // it actually compresses
}

TEST(JpegEncoder, BgrInputIsSwizzledNotMisread) {
  auto enc = JpegEncoder::create(90);
  const auto rgb = test_rgb();
  std::vector<std::uint8_t> bgr(rgb.size());
  for (std::size_t i = 0; i < rgb.size(); i += 3) {
    bgr[i] = rgb[i + 2];
    bgr[i + 1] = rgb[i + 1];
    bgr[i + 2] = rgb[i];
  }
  auto jpeg = (*enc)->encode(rgb_view(bgr, PixelLayout::kBgr8));
  ASSERT_TRUE(jpeg.ok());
  int w = 0, h = 0;
  const auto back = decode_rgb(*jpeg, w, h);
  EXPECT_GT(psnr(rgb.data(), back.data(), rgb.size()), 30.0);
}

TEST(JpegEncoder, Yuv420PlanesRoundTripTheLumaPlane) {
  auto enc = JpegEncoder::create(90);
  std::vector<std::uint8_t> y(std::size_t{kW} * kH), u(std::size_t{kW} * kH / 4), v(std::size_t{kW} * kH / 4);
  for (std::uint32_t r = 0; r < kH; ++r)
    for (std::uint32_t c = 0; c < kW; ++c) y[r * kW + c] = static_cast<std::uint8_t>((r + c) & 0xFF);
  for (std::size_t i = 0; i < u.size(); ++i) {
    u[i] = static_cast<std::uint8_t>(100 + i % 50);
    v[i] = 140;
  }
  ImageView f;
  f.layout = PixelLayout::kI420;
  f.width = kW;
  f.height = kH;
  f.planes = {y.data(), u.data(), v.data()};
  f.strides_bytes = {kW, kW / 2, kW / 2};
  auto jpeg = (*enc)->encode(f);
  ASSERT_TRUE(jpeg.ok()) << jpeg.error().message;
  tjhandle d = tjInitDecompress();
  std::vector<std::uint8_t> y2(std::size_t{kW} * kH), u2(std::size_t{kW} * kH / 4), v2(std::size_t{kW} * kH / 4);
  unsigned char* planes[3] = {y2.data(), u2.data(), v2.data()};
  int strides[3] = {static_cast<int>(kW), static_cast<int>(kW / 2), static_cast<int>(kW / 2)};
  ASSERT_EQ(tjDecompressToYUVPlanes(d, jpeg->data(), jpeg->size(), planes, kW, strides, kH, 0), 0);
  tjDestroy(d);
  EXPECT_GT(psnr(y.data(), y2.data(), y.size()), 30.0);
  EXPECT_GT(psnr(v.data(), v2.data(), v.size()), 30.0);
}

TEST(JpegEncoder, SteadyStateAllocatesNothingAndReusesTheBuffer) {
  auto enc = JpegEncoder::create(80);
  const auto rgb = test_rgb();
  const ImageView view = rgb_view(rgb);
  auto first = (*enc)->encode(view);  // warm-up: sizes the buffer
  ASSERT_TRUE(first.ok());
  const std::uint8_t* buffer = first->data();
  const auto before = g_news.load();
  for (int i = 0; i < 20; ++i) {
    auto j = (*enc)->encode(view);
    ASSERT_TRUE(j.ok());
    ASSERT_EQ(j->data(), buffer);
  }
  EXPECT_EQ(g_news.load() - before, 0u);
}

TEST(JpegEncoder, QualityOutsideOneToHundredIsRejected) {
  auto bad = JpegEncoder::create(0);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("JPEG: quality must be in [1, 100], got 0"), std::string::npos);
  auto enc = JpegEncoder::create(50);
  EXPECT_FALSE((*enc)->set_quality(101).ok());
  EXPECT_EQ((*enc)->quality(), 50);
}

TEST(JpegEncoder, LowerQualityGivesSmallerFiles) {
  auto enc = JpegEncoder::create(95);
  const auto rgb = test_rgb();
  const auto hi = (*enc)->encode(rgb_view(rgb))->size();
  ASSERT_TRUE((*enc)->set_quality(30).ok());
  const auto lo = (*enc)->encode(rgb_view(rgb))->size();
  EXPECT_LT(lo, hi);
}

TEST(JpegEncoder, PaddedRowsAreReadWithTheirStride) {
  auto enc = JpegEncoder::create(90);
  const auto rgb = test_rgb();
  constexpr std::uint32_t kStride = kW * 3 + 17;
  std::vector<std::uint8_t> padded(static_cast<std::size_t>(kStride) * kH, 0xAB);
  for (std::uint32_t y = 0; y < kH; ++y)
    std::copy_n(&rgb[std::size_t{y} * kW * 3], kW * 3, &padded[std::size_t{y} * kStride]);
  auto jpeg = (*enc)->encode(ImageView::packed(PixelLayout::kRgb8, padded.data(), kW, kH, kStride));
  ASSERT_TRUE(jpeg.ok()) << jpeg.error().message;
  int w = 0, h = 0;
  const auto back = decode_rgb(*jpeg, w, h);
  EXPECT_GT(psnr(rgb.data(), back.data(), rgb.size()), 30.0);
}

TEST(JpegEncoder, EmptyViewsAndUnencodableLayoutsAreNamedErrors) {
  auto enc = JpegEncoder::create(80);
  const auto empty = (*enc)->encode(ImageView{});
  ASSERT_FALSE(empty.ok());
  EXPECT_EQ(empty.error().code, ErrorCode::kInvalidArgument);
  const std::vector<std::uint8_t> px(std::size_t{kW} * kH * 4);
  const auto bgra = (*enc)->encode(ImageView::packed(PixelLayout::kBgra8, px.data(), kW, kH));
  ASSERT_FALSE(bgra.ok());
  EXPECT_EQ(bgra.error().code, ErrorCode::kUnsupported);
  EXPECT_NE(bgra.error().message.find("bgra8"), std::string::npos);
  ImageView no_chroma;
  no_chroma.layout = PixelLayout::kI420;
  no_chroma.width = kW;
  no_chroma.height = kH;
  no_chroma.planes = {px.data(), nullptr, nullptr};
  no_chroma.strides_bytes = {kW, kW / 2, kW / 2};
  const auto i420 = (*enc)->encode(no_chroma);
  ASSERT_FALSE(i420.ok());
  EXPECT_NE(i420.error().message.find("chroma"), std::string::npos);
  const auto short_rows = (*enc)->encode(ImageView::packed(PixelLayout::kRgb8, px.data(), kW, kH, kW * 3 - 1));
  EXPECT_EQ(short_rows.error().code, ErrorCode::kInvalidArgument);
}

TEST(JpegEncoder, OneShotEncodeGivesTheReusedEncodersBytes) {
  RgbImage img;
  img.resize(kW, kH);
  img.pixels = test_rgb();
  auto enc = JpegEncoder::create(85);
  const auto reused = (*enc)->encode(ImageView::of(img));
  ASSERT_TRUE(reused.ok());
  const auto once = encode_jpeg(img, 85);
  ASSERT_TRUE(once.ok());
  EXPECT_TRUE(std::equal(once->begin(), once->end(), reused->begin(), reused->end()));
  EXPECT_EQ(encode_jpeg(RgbImage{}, 85).error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(encode_jpeg(img, 0).error().code, ErrorCode::kInvalidArgument);
}
