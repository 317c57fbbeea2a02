// The cv::Mat adapters over grasp::image's libpng/libjpeg-turbo codecs, which the arm64 grasp-host
// uses instead of OpenCV imgcodecs. Built and run in every build, so the native suite covers the
// arm64 file-I/O path. The codecs themselves are tested in tests/unit/proto/image/.
#include "grasp/render/mat_codec.hpp"

#include <gtest/gtest.h>

#include <unistd.h>
#include <cstdio>
#include <filesystem>

#include <turbojpeg.h>

#include "grasp/render/render.hpp"
#if GRASP_TEST_IMGCODECS
#include <opencv2/imgcodecs.hpp>
#endif

namespace grasp::render {
namespace {

cv::Mat gradient_bgr(int w, int h) {
  cv::Mat m(h, w, CV_8UC3);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      m.at<cv::Vec3b>(y, x) =
          cv::Vec3b(static_cast<uchar>(x * 7), static_cast<uchar>(y * 5), static_cast<uchar>((x * y) & 0xFF));
    }
  }
  return m;
}

std::vector<std::uint8_t> jpeg_of(const cv::Mat& bgr, int quality) {
  tjhandle tj = tjInitCompress();
  unsigned char* buf = nullptr;
  unsigned long size = 0;
  const int rc = tjCompress2(tj, bgr.data, bgr.cols, static_cast<int>(bgr.step), bgr.rows, TJPF_BGR, &buf, &size,
                             TJSAMP_444, quality, 0);
  std::vector<std::uint8_t> out;
  if (rc == 0) out.assign(buf, buf + size);
  tjFree(buf);
  tjDestroy(tj);
  return out;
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

TEST(MatCodec, PngRoundTripKeepsBgrPixelsExactly) {
  const cv::Mat img = gradient_bgr(37, 23);
  auto png = codec::encode_png(img);
  ASSERT_TRUE(png.ok()) << png.error().describe();
  auto back = codec::decode_bgr(*png, "mem");
  ASSERT_TRUE(back.ok()) << back.error().describe();
  ASSERT_EQ(back->type(), CV_8UC3);
  EXPECT_EQ(cv::norm(img, *back, cv::NORM_INF), 0.0);
}

TEST(MatCodec, PngOfGreyDecodesToEqualChannels) {
  cv::Mat grey(10, 12, CV_8UC1);
  for (int i = 0; i < grey.rows * grey.cols; ++i) grey.data[i] = static_cast<uchar>(i * 3);
  auto png = codec::encode_png(grey);
  ASSERT_TRUE(png.ok()) << png.error().describe();
  auto back = codec::decode_bgr(*png, "mem");
  ASSERT_TRUE(back.ok()) << back.error().describe();
  std::vector<cv::Mat> ch;
  cv::split(*back, ch);
  for (const auto& c : ch) EXPECT_EQ(cv::norm(grey, c, cv::NORM_INF), 0.0);
}

TEST(MatCodec, PngWithAlphaIsComposedOverBlack) {
  cv::Mat bgra(4, 4, CV_8UC4, cv::Scalar(10, 200, 30, 255));
  bgra.at<cv::Vec4b>(0, 0) = cv::Vec4b(250, 250, 250, 0);  // fully transparent
  auto png = codec::encode_png(bgra);
  ASSERT_TRUE(png.ok()) << png.error().describe();
  auto back = codec::decode_bgr(*png, "mem");
  ASSERT_TRUE(back.ok()) << back.error().describe();
  EXPECT_EQ(back->at<cv::Vec3b>(0, 0), cv::Vec3b(0, 0, 0));
  EXPECT_EQ(back->at<cv::Vec3b>(2, 3), cv::Vec3b(10, 200, 30));
}

TEST(MatCodec, DecodesJpegWithinQuantisationError) {
  cv::Mat img(48, 64, CV_8UC3, cv::Scalar(40, 120, 220));
  img(cv::Rect(10, 10, 20, 20)).setTo(cv::Scalar(200, 30, 60));
  const auto jpg = jpeg_of(img, 95);
  ASSERT_FALSE(jpg.empty());
  auto back = codec::decode_bgr(jpg, "mem.jpg");
  ASSERT_TRUE(back.ok()) << back.error().describe();
  ASSERT_EQ(back->size(), img.size());
  // Mean absolute error per channel, q95 4:4:4: a few grey levels; a channel swap would be ~100.
  EXPECT_LT(cv::norm(img, *back, cv::NORM_L1) / (img.total() * 3.0), 4.0);
}

TEST(MatCodec, RejectsPngHeaderAboveTheSizeLimitBeforeDecoding) {
  auto png = codec::encode_png(gradient_bgr(16, 16));
  ASSERT_TRUE(png.ok());
  std::vector<std::uint8_t> bytes = *png;
  // IHDR: 8-byte signature, 4-byte length, "IHDR", width, height, ... then the CRC over type+data.
  ASSERT_EQ(std::string(bytes.begin() + 12, bytes.begin() + 16), "IHDR");
  put_be32(&bytes[16], 60000);
  put_be32(&bytes[20], 60000);
  put_be32(&bytes[29], crc32(&bytes[12], 17));
  auto r = codec::decode_bgr(bytes, "huge.png");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kTooLarge);
  EXPECT_NE(r.error().message.find("huge.png"), std::string::npos);
}

TEST(MatCodec, RejectsJpegHeaderAboveTheSizeLimit) {
  auto jpg = jpeg_of(gradient_bgr(16, 16), 80);
  ASSERT_FALSE(jpg.empty());
  std::size_t sof = 0;
  for (std::size_t i = 2; i + 9 < jpg.size(); ++i) {
    if (jpg[i] == 0xFF && jpg[i + 1] == 0xC0) {
      sof = i;
      break;
    }
  }
  ASSERT_NE(sof, 0u) << "no baseline SOF0 marker";
  // SOF0: FF C0, length(2), precision(1), height(2), width(2).
  jpg[sof + 5] = 0xEA;
  jpg[sof + 6] = 0x60;  // 60000
  jpg[sof + 7] = 0xEA;
  jpg[sof + 8] = 0x60;
  auto r = codec::decode_bgr(jpg, "huge.jpg");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kTooLarge);
}

TEST(MatCodec, RejectsTruncatedPngAsCorrupt) {
  auto png = codec::encode_png(gradient_bgr(64, 64));
  ASSERT_TRUE(png.ok());
  std::vector<std::uint8_t> cut(png->begin(), png->begin() + static_cast<std::ptrdiff_t>(png->size() / 2));
  auto r = codec::decode_bgr(cut, "cut.png");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(r.error().message.find("cut.png"), std::string::npos);
}

TEST(MatCodec, RejectsOtherFormatsNamingTheInput) {
  const std::vector<std::uint8_t> bmp = {'B', 'M', 0, 0, 0, 0, 0, 0, 0, 0};
  auto r = codec::decode_bgr(bmp, "shelf.bmp");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kUnsupported);
  EXPECT_NE(r.error().message.find("shelf.bmp"), std::string::npos);
  EXPECT_FALSE(codec::decode_bgr({}, "empty").ok());
}

TEST(MatCodec, RejectsPixelTypesPngCannotHold) {
  EXPECT_EQ(codec::encode_png(cv::Mat(4, 4, CV_32FC3)).error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(codec::encode_png(cv::Mat()).error().code, ErrorCode::kInvalidArgument);
}

// Through the public API, whichever backend this build selected.
TEST(RenderFiles, WrittenPngReadsBackWithTheSamePixels) {
  const auto path = std::filesystem::temp_directory_path() / ("grasp_render_io_" + std::to_string(::getpid()) + ".png");
  const cv::Mat img = gradient_bgr(20, 30);
  ASSERT_TRUE(write_png(img, path.string()).ok());
  auto back = read_image(path.string());
  std::filesystem::remove(path);
  ASSERT_TRUE(back.ok()) << back.error().describe();
  EXPECT_EQ(cv::norm(img, *back, cv::NORM_INF), 0.0);
}

#if GRASP_TEST_IMGCODECS
TEST(MatCodec, AgreesWithOpenCvImgcodecsBothWays) {
  const cv::Mat img = gradient_bgr(31, 17);
  auto ours = codec::encode_png(img);
  ASSERT_TRUE(ours.ok());
  const cv::Mat by_cv = cv::imdecode(*ours, cv::IMREAD_COLOR);
  EXPECT_EQ(cv::norm(img, by_cv, cv::NORM_INF), 0.0);
  std::vector<std::uint8_t> theirs;
  ASSERT_TRUE(cv::imencode(".png", img, theirs));
  auto back = codec::decode_bgr(theirs, "cv.png");
  ASSERT_TRUE(back.ok()) << back.error().describe();
  EXPECT_EQ(cv::norm(img, *back, cv::NORM_INF), 0.0);
}
#endif

}  // namespace
}  // namespace grasp::render
