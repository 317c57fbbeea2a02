#include <gtest/gtest.h>

#include <fstream>

#include "grasp/hal/replay_camera.hpp"
#include "grasp/image/file.hpp"
#include "grasp/image/jpeg.hpp"
#include "grasp/testing/temp_dir.hpp"

using namespace grasp::hal;
using grasp::ErrorCode;
using grasp::testing::TempDir;
namespace fs = std::filesystem;

namespace {

constexpr std::uint32_t kW = 64, kH = 48;

std::vector<std::uint8_t> solid(std::uint8_t r, std::uint8_t g, std::uint8_t b) {
  std::vector<std::uint8_t> px(std::size_t{kW} * kH * 3);
  for (std::size_t i = 0; i < px.size(); i += 3) {
    px[i] = r;
    px[i + 1] = g;
    px[i + 2] = b;
  }
  return px;
}

grasp::image::ImageView rgb_view(const std::vector<std::uint8_t>& rgb) {
  return grasp::image::ImageView::packed(grasp::image::PixelLayout::kRgb8, rgb.data(), kW, kH);
}

void write_jpeg(const fs::path& file, const std::vector<std::uint8_t>& rgb) {
  auto enc = grasp::image::JpegEncoder::create(95);
  auto bytes = (*enc)->encode(rgb_view(rgb));
  EXPECT_TRUE(grasp::image::write_file(file, *bytes).ok());
}

// Folder: 000.png (red), 001.jpg (green), notes.txt (ignored).
struct Folder {
  Folder() {
    const auto red = solid(255, 0, 0);
    EXPECT_TRUE(grasp::image::write_png_file(dir.path() / "000.png", rgb_view(red)).ok());
    write_jpeg(dir.path() / "001.jpg", solid(0, 255, 0));
    std::ofstream(dir.path() / "notes.txt") << "not a frame";
  }
  TempDir dir;
};

}  // namespace

TEST(ReplayCamera, PlaysFramesInNameOrderAndLoops) {
  Folder f;
  ManualClock clock(0);
  auto cam = ReplayCamera::create(clock, {.folder = f.dir.path()});
  ASSERT_TRUE(cam.ok()) << cam.error().message;
  EXPECT_EQ((*cam)->frame_files(), 2u);
  auto cfg = (*cam)->configure({.width = 1, .height = 1, .format = PixelFormat::kRgb24, .fps = 10});
  ASSERT_TRUE(cfg.ok());
  EXPECT_EQ(cfg->width, kW);  // the replay's own size wins
  EXPECT_EQ(cfg->height, kH);
  ASSERT_TRUE((*cam)->start().ok());
  const std::array<std::uint8_t, 3> expect[3] = {{255, 0, 0}, {0, 255, 0}, {255, 0, 0}};
  for (int i = 0; i < 3; ++i) {
    auto fr = (*cam)->next_frame(1'000'000);
    ASSERT_TRUE(fr.ok()) << fr.error().message;
    EXPECT_EQ(fr->sequence, static_cast<std::uint64_t>(i));
    EXPECT_EQ(fr->capture_time_us, i * 100'000);  // paced by the clock at 10 fps
    const std::uint8_t* px = fr->planes[0] + std::size_t{kH / 2} * fr->strides_bytes[0] + std::size_t{kW / 2} * 3;
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(px[c], expect[i][c], 3) << "frame " << i << " channel " << c;
    (*cam)->release(*fr);
  }
}

TEST(ReplayCamera, Yuv420OutputHasJfifLumaAndChroma) {
  Folder f;
  ManualClock clock(0);
  auto cam = ReplayCamera::create(clock, {.folder = f.dir.path()});
  ASSERT_TRUE((*cam)->configure({.format = PixelFormat::kYuv420, .fps = 30}).ok());
  ASSERT_TRUE((*cam)->start().ok());
  auto fr = (*cam)->next_frame(1'000'000);  // pure red
  ASSERT_TRUE(fr.ok());
  EXPECT_NEAR(fr->planes[0][0], 0.299 * 255, 1.0);
  EXPECT_NEAR(fr->planes[1][0], 128 - 0.168736 * 255, 1.0);
  EXPECT_NEAR(fr->planes[2][0], 128 + 0.5 * 255, 1.0);
  EXPECT_EQ(fr->strides_bytes[1], kW / 2);
}

TEST(ReplayCamera, TimesOutWhenTheNextFrameIsNotDueYet) {
  Folder f;
  ManualClock clock(0);
  auto cam = ReplayCamera::create(clock, {.folder = f.dir.path()});
  ASSERT_TRUE((*cam)->configure({.format = PixelFormat::kRgb24, .fps = 1}).ok());
  ASSERT_TRUE((*cam)->start().ok());
  auto first = (*cam)->next_frame(10'000);
  ASSERT_TRUE(first.ok());
  (*cam)->release(*first);
  auto second = (*cam)->next_frame(10'000);  // due at 1 s
  ASSERT_FALSE(second.ok());
  EXPECT_EQ(second.error().code, ErrorCode::kTimeout);
  EXPECT_EQ(clock.now_us(), 10'000);
}

TEST(ReplayCamera, NonLoopingReplayEndsAfterTheLastFrame) {
  Folder f;
  ManualClock clock(0);
  auto cam = ReplayCamera::create(clock, {.folder = f.dir.path(), .loop = false});
  ASSERT_TRUE((*cam)->configure({.format = PixelFormat::kRgb24, .fps = 30}).ok());
  ASSERT_TRUE((*cam)->start().ok());
  for (int i = 0; i < 2; ++i) {
    auto fr = (*cam)->next_frame(1'000'000);
    ASSERT_TRUE(fr.ok());
    (*cam)->release(*fr);
  }
  auto end = (*cam)->next_frame(1'000'000);
  ASSERT_FALSE(end.ok());
  EXPECT_EQ(end.error().code, ErrorCode::kNotFound);
}

TEST(ReplayCamera, HoldingTwoFramesIsAnError) {
  Folder f;
  ManualClock clock(0);
  auto cam = ReplayCamera::create(clock, {.folder = f.dir.path()});
  ASSERT_TRUE((*cam)->configure({.format = PixelFormat::kRgb24, .fps = 30}).ok());
  ASSERT_TRUE((*cam)->start().ok());
  ASSERT_TRUE((*cam)->next_frame(1'000'000).ok());
  EXPECT_FALSE((*cam)->next_frame(1'000'000).ok());
}

TEST(ReplayCamera, EmptyOrMissingFolderNamesIt) {
  TempDir empty;
  ManualClock clock(0);
  auto a = ReplayCamera::create(clock, {.folder = empty.path()});
  ASSERT_FALSE(a.ok());
  EXPECT_NE(a.error().message.find(empty.path().string() + " has no .jpg/.jpeg/.png frames"), std::string::npos);
  auto b = ReplayCamera::create(clock, {.folder = empty.path() / "nope"});
  ASSERT_FALSE(b.ok());
  EXPECT_NE(b.error().message.find("nope not found"), std::string::npos);
}

// The codecs' own bounds and corrupt-file handling are tested in tests/unit/proto/image/.
TEST(ReplayCamera, FramesAboveMaxPixelsAreRefusedNamingTheFile) {
  Folder f;
  ManualClock clock(0);
  auto cam = ReplayCamera::create(clock, {.folder = f.dir.path(), .max_pixels = kW * kH - 1});
  ASSERT_TRUE(cam.ok());
  auto cfg = (*cam)->configure({.format = PixelFormat::kRgb24, .fps = 30});
  ASSERT_FALSE(cfg.ok());
  EXPECT_EQ(cfg.error().code, ErrorCode::kTooLarge);
  EXPECT_NE(cfg.error().message.find("camera: "), std::string::npos) << cfg.error().message;
  EXPECT_NE(cfg.error().message.find("000.png"), std::string::npos) << cfg.error().message;
}

TEST(ReplayCamera, CorruptFrameIsAnErrorNotACrash) {
  Folder f;
  ManualClock clock(0);
  auto cam = ReplayCamera::create(clock, {.folder = f.dir.path(), .loop = false});
  ASSERT_TRUE((*cam)->configure({.format = PixelFormat::kRgb24, .fps = 30}).ok());
  std::ofstream(f.dir.path() / "001.jpg", std::ios::binary | std::ios::trunc) << "\xFF\xD8\xFFgarbage";
  ASSERT_TRUE((*cam)->start().ok());
  auto first = (*cam)->next_frame(1'000'000);
  ASSERT_TRUE(first.ok());
  (*cam)->release(*first);
  auto bad = (*cam)->next_frame(1'000'000);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("001.jpg"), std::string::npos) << bad.error().message;
}
