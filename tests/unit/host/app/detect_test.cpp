// grasp-host detect on generated images with the embedded detector: the --json shape, the box
// found where the object was drawn, the annotated PNG, and the errors for bad input.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "grasp/image/file.hpp"
#include "grasp/image/jpeg.hpp"
#include "grasp/testing/temp_dir.hpp"
#include "run_cli.hpp"

namespace grasp::host {
namespace {

using grasp::testing::run_grasp_host;
using grasp::testing::TempDir;
using grasp::testing::touch;

constexpr int kWidth = 320;
constexpr int kHeight = 240;
// A red block drawn on a dark-grey table: x 48..112, y 72..136 (pixels).
constexpr double kBlockCx = 80.0 / kWidth;
constexpr double kBlockCy = 104.0 / kHeight;

// Written with grasp::image, not OpenCV's imgcodecs: the arm64 build has no imgcodecs, and the test
// runs there too.
std::filesystem::path write_scene(const std::filesystem::path& path) {
  grasp::image::RgbImage rgb;
  rgb.resize(kWidth, kHeight);
  for (std::uint32_t v = 0; v < rgb.height; ++v) {
    for (std::uint32_t u = 0; u < rgb.width; ++u) {
      const bool block = u >= 48 && u <= 112 && v >= 72 && v <= 136;
      std::uint8_t* px = rgb.pixels.data() + (static_cast<std::size_t>(v) * rgb.width + u) * 3;
      px[0] = block ? 210 : 60;
      px[1] = block ? 30 : 60;
      px[2] = block ? 30 : 60;
    }
  }
  if (path.extension() == ".jpg") {
    auto jpeg = grasp::image::encode_jpeg(rgb, 95);
    EXPECT_TRUE(jpeg.ok());
    if (jpeg) {
      EXPECT_TRUE(grasp::image::write_file(path, *jpeg).ok());
    }
  } else {
    const auto view =
        grasp::image::ImageView::packed(grasp::image::PixelLayout::kRgb8, rgb.pixels.data(), rgb.width, rgb.height);
    EXPECT_TRUE(grasp::image::write_png_file(path, view).ok());
  }
  return path;
}

class Detect : public ::testing::Test {
 protected:
  TempDir dir_;
};

void expect_one_red_block(const std::string& json_text) {
  const auto j = nlohmann::json::parse(json_text, nullptr, false);
  ASSERT_FALSE(j.is_discarded()) << json_text;
  ASSERT_TRUE(j.is_object());
  ASSERT_EQ(j.size(), 1u) << j.dump();  // {"detections": [...]} and nothing else
  const auto& dets = j.at("detections");
  ASSERT_TRUE(dets.is_array());
  ASSERT_EQ(dets.size(), 1u) << j.dump();
  const auto& d = dets[0];
  EXPECT_EQ(d.at("label"), "red block");
  ASSERT_TRUE(d.at("box").is_array());
  ASSERT_EQ(d.at("box").size(), 4u);
  EXPECT_NEAR(d["box"][0].get<double>(), kBlockCx, 0.03);
  EXPECT_NEAR(d["box"][1].get<double>(), kBlockCy, 0.03);
  EXPECT_GT(d.at("logit").get<double>(), 0.0);
}

TEST_F(Detect, JsonHasOneBoxWhereTheRedBlockWasDrawnInAPng) {
  const auto img = write_scene(dir_.path() / "scene.png");
  const auto r = run_grasp_host({"detect", img.string(), "--query", "red block", "--json"});
  ASSERT_EQ(r.exit_code, kExitOk) << r.err;
  expect_one_red_block(r.out);
}

TEST_F(Detect, JsonHasOneBoxWhereTheRedBlockWasDrawnInAJpeg) {
  const auto img = write_scene(dir_.path() / "scene.jpg");
  const auto r = run_grasp_host({"detect", img.string(), "-q", "red block", "--json"});
  ASSERT_EQ(r.exit_code, kExitOk) << r.err;
  expect_one_red_block(r.out);
}

TEST_F(Detect, WordsNameTheDetectorTheSizeAndEachDetection) {
  const auto img = write_scene(dir_.path() / "scene.png");
  const auto r = run_grasp_host({"detect", img.string(), "-q", "red block", "-q", "blue ball"});
  ASSERT_EQ(r.exit_code, kExitOk) << r.err;
  EXPECT_NE(r.out.find("320x240, 1 detection(s)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("red block"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("blue ball"), std::string::npos) << r.out;  // nothing blue was drawn
}

TEST_F(Detect, PngWritesTheAnnotatedImage) {
  const auto img = write_scene(dir_.path() / "scene.png");
  const auto out = dir_.path() / "boxes.png";
  const auto r = run_grasp_host({"detect", img.string(), "-q", "red block", "--png", out.string()});
  ASSERT_EQ(r.exit_code, kExitOk) << r.err;
  const auto back = grasp::image::read_image_file(out, {});
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(back->width, static_cast<std::uint32_t>(kWidth));
  EXPECT_EQ(back->height, static_cast<std::uint32_t>(kHeight));
}

TEST_F(Detect, MissingImageIsARuntimeErrorNamingThePath) {
  const auto path = (dir_.path() / "absent.png").string();
  const auto r = run_grasp_host({"detect", path, "-q", "red block"});
  EXPECT_EQ(r.exit_code, kExitError);
  EXPECT_NE(r.err.find("grasp-host detect: " + path + ": cannot open"), std::string::npos) << r.err;
  EXPECT_EQ(r.out, "");
}

TEST_F(Detect, UndecodableImageIsARuntimeError) {
  const auto path = dir_.path() / "truncated.jpg";
  grasp::testing::touch(path, std::string("\xFF\xD8\xFF\xE0 not really a jpeg", 22));
  const auto r = run_grasp_host({"detect", path.string(), "-q", "red block"});
  EXPECT_EQ(r.exit_code, kExitError);
  EXPECT_NE(r.err.find("grasp-host detect: "), std::string::npos) << r.err;
}

TEST_F(Detect, NoQueryIsAUsageError) {
  const auto img = write_scene(dir_.path() / "scene.png");
  const auto r = run_grasp_host({"detect", img.string()});
  EXPECT_EQ(r.exit_code, kExitUsage);
  EXPECT_NE(r.err.find("--query"), std::string::npos) << r.err;
}

TEST_F(Detect, GdinoWithoutAModelOrWithoutLibtorchIsAUsageError) {
  const auto img = write_scene(dir_.path() / "scene.png");
  const auto r = run_grasp_host({"detect", img.string(), "-q", "red block", "--detector", "gdino"});
  EXPECT_EQ(r.exit_code, kExitUsage);
  EXPECT_NE(r.err.find("grasp-host detect: --detector gdino"), std::string::npos) << r.err;
}

// The plugin is looked for only in $GRASP_PLUGIN_DIR when that is set.
TEST_F(Detect, AMissingGdinoPluginNamesThePackageToInstall) {
  const auto img = write_scene(dir_.path() / "scene.png");
  ::setenv("GRASP_PLUGIN_DIR", dir_.path().c_str(), 1);
  const auto r = run_grasp_host(
      {"detect", img.string(), "-q", "red block", "--model", (dir_.path() / "model.pt").string(), "--vocab", "v"});
  ::unsetenv("GRASP_PLUGIN_DIR");
  EXPECT_EQ(r.exit_code, kExitError);
  EXPECT_NE(r.err.find("libgrasp_gdino.so is not installed (looked in " + dir_.path().string() + ")"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("apt install grasp-host-gdino"), std::string::npos) << r.err;
}

TEST_F(Detect, KserveNeedsAUrlAndAVocab) {
  const auto img = write_scene(dir_.path() / "scene.png");
  auto r = run_grasp_host({"detect", img.string(), "-q", "red block", "--detector", "kserve"});
  EXPECT_EQ(r.exit_code, kExitUsage);
  EXPECT_NE(r.err.find("--detector kserve needs --url URL"), std::string::npos) << r.err;
  r = run_grasp_host({"detect", img.string(), "-q", "red block", "--detector", "kserve", "--url", "ftp://x"});
  EXPECT_EQ(r.exit_code, kExitUsage);
  EXPECT_NE(r.err.find("--detector kserve needs --vocab FILE"), std::string::npos) << r.err;
  touch((dir_.path() / "vocab.txt").string(), "[PAD]\n[UNK]\n[CLS]\n[SEP]\n.\n");
  r = run_grasp_host({"detect", img.string(), "-q", "red block", "--detector", "kserve", "--url", "ftp://x", "--vocab",
                      (dir_.path() / "vocab.txt").string()});
  EXPECT_EQ(r.exit_code, kExitUsage);
  EXPECT_NE(r.err.find("kserve.url: must start with http:// or https://"), std::string::npos) << r.err;
}

TEST_F(Detect, KserveWithNoServerIsANamedRuntimeError) {
  const auto img = write_scene(dir_.path() / "scene.png");
  touch((dir_.path() / "vocab.txt").string(), "[PAD]\n[UNK]\n[CLS]\n[SEP]\n.\nred\nblock\n");
  const auto r = run_grasp_host({"detect", img.string(), "-q", "red block", "--detector", "kserve", "--url",
                                 "http://127.0.0.1:1", "--vocab", (dir_.path() / "vocab.txt").string()});
  EXPECT_EQ(r.exit_code, kExitError);
  EXPECT_NE(r.err.find("grasp-host detect: kserve server down: "), std::string::npos) << r.err;
}

#ifdef GRASP_HAVE_GDINO_PLUGIN
TEST_F(Detect, AMissingGdinoModelIsReportedNotTheVocabBesideIt) {
  const auto img = write_scene(dir_.path() / "scene.png");
  const auto r =
      run_grasp_host({"detect", img.string(), "-q", "red block", "--detector", "gdino", "--model", "/missing.pt"});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("GroundingDINO model /missing.pt: no such file"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("vocab"), std::string::npos) << r.err;
}
#endif

}  // namespace
}  // namespace grasp::host
