// The replay camera's MCAP source: the frames of its camera's topic in a recording, in order,
// looped; the other camera's frames and other topics are skipped.
#include <gtest/gtest.h>

#include "grasp/hal/replay_camera.hpp"
#include "grasp/image/jpeg.hpp"
#include "grasp/mcap/file.hpp"
#include "grasp/mcap/foxglove.hpp"
#include "grasp/mcap/writer.hpp"
#include "grasp/testing/temp_dir.hpp"

using namespace grasp::hal;
using grasp::ErrorCode;
using grasp::testing::TempDir;
namespace fs = std::filesystem;
namespace mc = grasp::mcap;

namespace {

constexpr std::uint32_t kW = 64, kH = 48;

std::vector<std::uint8_t> solid_jpeg(std::uint8_t r, std::uint8_t g, std::uint8_t b) {
  std::vector<std::uint8_t> px(std::size_t{kW} * kH * 3);
  for (std::size_t i = 0; i < px.size(); i += 3) {
    px[i] = r;
    px[i + 1] = g;
    px[i + 2] = b;
  }
  auto enc = grasp::image::JpegEncoder::create(95);
  auto bytes = (*enc)->encode(grasp::image::ImageView::packed(grasp::image::PixelLayout::kRgb8, px.data(), kW, kH));
  return {bytes->begin(), bytes->end()};
}

std::span<const std::uint8_t> bytes_of(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

// Effector: red, green, blue; shelf: one white frame in between; a telemetry message too.
fs::path write_recording(const fs::path& dir) {
  const fs::path path = dir / "rec.mcap";
  auto w = mc::Writer::open(std::move(mc::FileSink::create(path.string()).value()), {"", "t", 1024}).value();
  const auto img = w->add_schema("foxglove.CompressedImage", "jsonschema", bytes_of("{}")).value();
  const auto eff = w->add_channel(img, "/effector/image", "json").value();
  const auto shelf = w->add_channel(img, "/shelf/image", "json").value();
  const auto tel = w->add_channel(img, "/telemetry", "json").value();
  const std::uint8_t colours[3][3] = {{255, 0, 0}, {0, 255, 0}, {0, 0, 255}};
  for (int i = 0; i < 3; ++i) {
    const auto j = mc::compressed_image_json(i, "effector", solid_jpeg(colours[i][0], colours[i][1], colours[i][2]));
    EXPECT_TRUE(w->write(eff, i, i, bytes_of(j)));
    if (i == 1) {
      EXPECT_TRUE(w->write(shelf, i, i, bytes_of(mc::compressed_image_json(i, "shelf", solid_jpeg(255, 255, 255)))));
      EXPECT_TRUE(w->write(tel, i, i, bytes_of(R"({"fsm_state":"SEARCH"})")));
    }
  }
  EXPECT_TRUE(w->close());
  return path;
}

// The dominant channel of the centre pixel: 0 red, 1 green, 2 blue.
int centre_colour(const FrameView& f) {
  const std::uint8_t* px = f.planes[0] + std::size_t{kH / 2} * f.strides_bytes[0] + std::size_t{kW / 2} * 3;
  return px[0] > 200 ? 0 : px[1] > 200 ? 1 : 2;
}

}  // namespace

TEST(McapReplayCamera, PlaysItsCamerasFramesInOrderAndLoops) {
  TempDir dir;
  const auto path = write_recording(dir.path());
  ManualClock clock(0);
  auto cam = ReplayCamera::create(clock, {.folder = path, .mcap_topic = "/effector/image"});
  ASSERT_TRUE(cam.ok()) << cam.error().message;
  EXPECT_EQ((*cam)->frame_files(), 3u);
  auto cfg = (*cam)->configure({.width = 1, .height = 1, .format = PixelFormat::kRgb24, .fps = 1000});
  ASSERT_TRUE(cfg.ok()) << cfg.error().message;
  EXPECT_EQ(cfg->width, kW);
  EXPECT_EQ(cfg->height, kH);
  ASSERT_TRUE((*cam)->start().ok());
  std::vector<int> seen;
  for (int i = 0; i < 7; ++i) {
    auto fr = (*cam)->next_frame(1'000'000);
    ASSERT_TRUE(fr.ok()) << fr.error().message;
    seen.push_back(centre_colour(*fr));
    (*cam)->release(*fr);
  }
  EXPECT_EQ(seen, (std::vector<int>{0, 1, 2, 0, 1, 2, 0}));
}

TEST(McapReplayCamera, PlaysTheShelfTopicForTheShelfCamera) {
  TempDir dir;
  const auto path = write_recording(dir.path());
  ManualClock clock(0);
  auto cam = ReplayCamera::create(clock, {.folder = path, .mcap_topic = "/shelf/image"});
  ASSERT_TRUE(cam.ok()) << cam.error().message;
  EXPECT_EQ((*cam)->frame_files(), 1u);
}

TEST(McapReplayCamera, ARecordingWithoutTheTopicIsNamedInTheError) {
  TempDir dir;
  const auto path = write_recording(dir.path());
  ManualClock clock(0);
  auto cam = ReplayCamera::create(clock, {.folder = path, .mcap_topic = "/wrist/image"});
  ASSERT_FALSE(cam.ok());
  EXPECT_EQ(cam.error().code, ErrorCode::kNotFound);
  EXPECT_NE(cam.error().message.find("has no frames on /wrist/image"), std::string::npos) << cam.error().message;
}

TEST(McapReplayCamera, ANonMcapFileIsABadMagicError) {
  TempDir dir;
  const fs::path path = dir.path() / "junk.mcap";
  std::FILE* f = std::fopen(path.c_str(), "wb");
  std::fputs("this is not an mcap file", f);
  std::fclose(f);
  ManualClock clock(0);
  auto cam = ReplayCamera::create(clock, {.folder = path});
  ASSERT_FALSE(cam.ok());
  EXPECT_EQ(cam.error().code, ErrorCode::kBadMagic);
  EXPECT_NE(cam.error().message.find("junk.mcap"), std::string::npos) << cam.error().message;
}
