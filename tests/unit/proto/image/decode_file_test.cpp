// Format sniffing and the file helpers (the replay camera's and render's file reading).
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "grasp/image/decode.hpp"
#include "grasp/image/file.hpp"
#include "grasp/image/jpeg.hpp"
#include "grasp/image/png.hpp"

namespace grasp::image {
namespace {

namespace fs = std::filesystem;

// A fresh directory under the system temp dir, removed at the end of the test.
class TempDir {
 public:
  TempDir() {
    std::string tmpl = (fs::temp_directory_path() / "grasp-image-XXXXXX").string();
    path_ = ::mkdtemp(tmpl.data());
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  [[nodiscard]] const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

RgbImage solid(std::uint32_t w, std::uint32_t h, std::uint8_t r, std::uint8_t g, std::uint8_t b) {
  RgbImage img;
  img.resize(w, h);
  for (std::size_t i = 0; i < img.pixels.size(); i += 3) {
    img.pixels[i] = r;
    img.pixels[i + 1] = g;
    img.pixels[i + 2] = b;
  }
  return img;
}

TEST(DecodeImage, TellsJpegFromPngByTheSignatureNotTheName) {
  const RgbImage red = solid(8, 6, 255, 0, 0);
  const auto png = encode_png(ImageView::of(red)).value();
  const auto jpg = encode_jpeg(red, 95).value();
  EXPECT_EQ(sniff_format(png), ImageFormat::kPng);
  EXPECT_EQ(sniff_format(jpg), ImageFormat::kJpeg);
  RgbImage out;
  ASSERT_TRUE(decode_image(png, {}, out).ok());
  EXPECT_EQ(out.pixels, red.pixels);
  ASSERT_TRUE(decode_image(jpg, {}, out).ok());
  EXPECT_EQ(out.width, 8U);
  EXPECT_NEAR(out.pixels[0], 255, 8);
}

TEST(DecodeImage, OtherFormatsAndNothingAreNamedErrors) {
  const std::vector<std::uint8_t> bmp = {'B', 'M', 0, 0, 0, 0, 0, 0, 0, 0};
  EXPECT_EQ(sniff_format(bmp), ImageFormat::kUnknown);
  RgbImage out;
  const auto st = decode_image(bmp, {}, out);
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.error().code, ErrorCode::kUnsupported);
  EXPECT_NE(st.error().message.find("neither PNG nor JPEG"), std::string::npos);
  EXPECT_EQ(decode_image({}, {}, out).error().code, ErrorCode::kTruncated);
}

TEST(ImageFile, WrittenPngReadsBackWithTheSamePixels) {
  TempDir d;
  const RgbImage img = solid(20, 30, 1, 2, 3);
  ASSERT_TRUE(write_png_file(d.path() / "x.png", ImageView::of(img)).ok());
  auto back = read_image_file(d.path() / "x.png", {});
  ASSERT_TRUE(back.ok()) << back.error().describe();
  EXPECT_EQ(back->pixels, img.pixels);
}

TEST(ImageFile, OversizedImageIsRefusedBeforeDecodingAndNamesTheFile) {
  TempDir d;
  const RgbImage img = solid(64, 48, 0, 255, 0);
  ASSERT_TRUE(write_png_file(d.path() / "000.png", ImageView::of(img)).ok());
  ASSERT_TRUE(write_file(d.path() / "001.jpg", encode_jpeg(img, 90).value()).ok());
  DecodeLimits lim;
  lim.max_pixels = 100;
  for (const char* name : {"000.png", "001.jpg"}) {
    RgbImage out;
    const auto st = read_image_file(d.path() / name, lim, out);
    ASSERT_FALSE(st.ok()) << name;
    EXPECT_EQ(st.error().code, ErrorCode::kTooLarge);
    EXPECT_NE(st.error().message.find(name), std::string::npos) << st.error().message;
    EXPECT_NE(st.error().message.find("64x48"), std::string::npos) << st.error().message;
    EXPECT_EQ(out.pixels.capacity(), 0U);
  }
}

TEST(ImageFile, FileLargerThanMaxBytesIsRefusedBeforeReading) {
  TempDir d;
  ASSERT_TRUE(write_png_file(d.path() / "a.png", ImageView::of(solid(16, 16, 9, 9, 9))).ok());
  DecodeLimits lim;
  lim.max_bytes = 10;
  const auto r = read_image_file(d.path() / "a.png", lim);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kTooLarge);
  EXPECT_NE(r.error().message.find("max_bytes 10"), std::string::npos) << r.error().message;
}

TEST(ImageFile, CorruptJpegIsAnErrorNotACrash) {
  TempDir d;
  std::ofstream(d.path() / "bad.jpg", std::ios::binary) << "\xFF\xD8\xFFgarbage";
  const auto r = read_image_file(d.path() / "bad.jpg", {});
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("bad.jpg"), std::string::npos);
}

TEST(ImageFile, MissingFileAndUnwritablePathAreNamed) {
  const auto r = read_image_file("/nonexistent-dir/shelf.jpg", {});
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kNotFound);
  EXPECT_NE(r.error().message.find("/nonexistent-dir/shelf.jpg: cannot open"), std::string::npos);
  const RgbImage img = solid(2, 2, 0, 0, 0);
  const auto w = write_png_file("/nonexistent-dir/x.png", ImageView::of(img));
  ASSERT_FALSE(w.ok());
  EXPECT_EQ(w.error().code, ErrorCode::kIo);
  EXPECT_NE(w.error().message.find("/nonexistent-dir/x.png"), std::string::npos);
}

}  // namespace
}  // namespace grasp::image
