// The libtorch backend against the tiny TorchScript model written by make_tiny_gdino.py (see
// its docstring for how outputs follow inputs). Built only when Torch is found.
#include "grasp/perception/gdino.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

namespace grasp::perception {
namespace {

const std::filesystem::path kDir = GRASP_TINY_GDINO_DIR;

GdinoConfig tiny_config() {
  GdinoConfig c;
  c.model = kDir / "tiny_gdino.pt";
  c.vocab = kDir / "vocab.txt";
  // A small canvas and resize rule of the same kind as upstream's (short side 800, long side
  // <= 1333, canvas 1333x800): short side 48, long side <= 80, canvas 80x48.
  c.input_width = 80;
  c.input_height = 48;
  c.resize_short_side = 48;
  c.resize_max_side = 80;
  return c;
}

image::RgbImage solid(int w, int h, std::uint8_t r, std::uint8_t g, std::uint8_t b) {
  image::RgbImage img;
  img.resize(w, h);
  for (std::size_t i = 0; i < img.pixels.size(); i += 3) {
    img.pixels[i] = r;
    img.pixels[i + 1] = g;
    img.pixels[i + 2] = b;
  }
  return img;
}

double sigmoid(double x) { return 1.0 / (1.0 + std::exp(-x)); }

std::vector<Detection> with_label(const std::vector<Detection>& d, const std::string& label) {
  std::vector<Detection> out;
  for (const auto& x : d)
    if (x.label == label) out.push_back(x);
  std::sort(out.begin(), out.end(), [](const Detection& a, const Detection& b) { return a.box.cx < b.box.cx; });
  return out;
}

class Gdino : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto d = GdinoDetector::create(tiny_config());
    ASSERT_TRUE(d.ok()) << d.error().message;
    det_ = std::move(d).value().release();
  }
  static void TearDownTestSuite() {
    delete det_;
    det_ = nullptr;
  }
  static GdinoDetector* det_;
};
GdinoDetector* Gdino::det_ = nullptr;

// Caption "dim cube . bright ball ." -> [CLS] dim cube . bright ball . [SEP].
// Each phrase's 3 slots (2 words + its ".") see their own block: dim cube's max is its "."
// (0.5; "dim" 0.3 counts, "cube" 0.05 does not), bright ball's max is "bright" (0.9).
TEST_F(Gdino, PhrasesMapToTheirQueriesWithPerPhrasePositionIds) {
  const std::vector<std::string> q = {"dim cube", "bright ball"};
  auto r = det_->detect(solid(64, 48, 0, 0, 0), q);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->size(), 6U);
  // Query-slot order, as upstream predict() returns them (not sorted): dim cube's slots come first
  // although bright ball's logits are higher.
  EXPECT_EQ((*r)[0].label, "dim cube");
  EXPECT_EQ((*r)[3].label, "bright ball");
  for (const auto& label : q) {
    const auto d = with_label(*r, label);
    ASSERT_EQ(d.size(), 3U) << label;
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(d[k].box.cx, 0.05 + 0.1 * k, 1e-6) << label;  // position ids 0,1,2 in each phrase
      EXPECT_NEAR(d[k].logit, label == "dim cube" ? 0.5 : 0.9, 1e-6);
    }
  }
}

// The tiny model reports the unpadded region of img_mask as cy = vh / (vh + vw), and raises when
// a padded pixel is not zero or the frame is not at the canvas's top-left.
TEST_F(Gdino, ImageIsResizedKeepingItsAspectIntoThePaddedCanvasAndNormalizedAsRgb) {
  const std::vector<std::string> q = {"bright ball"};
  auto r = det_->detect(solid(640, 480, 255, 10, 128), q);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_FALSE(r->empty());
  const Box& b = (*r)[0].box;
  EXPECT_NEAR(b.cy, 48.0 / (48.0 + 64.0), 1e-6);                   // 640x480 -> 64x48 of the 80x48 canvas
  EXPECT_NEAR(b.h, sigmoid((255 / 255.0 - 0.485) / 0.229), 1e-5);  // R channel, ImageNet mean/std
  EXPECT_NEAR(b.w, sigmoid((128 / 255.0 - 0.406) / 0.225), 1e-5);  // B channel
}

TEST_F(Gdino, AWideFrameIsLimitedByTheLongSide) {
  const std::vector<std::string> q = {"bright ball"};
  auto r = det_->detect(solid(96, 48, 0, 0, 0), q);  // 2:1: short side int(round(80 * 48 / 96)) = 40
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_FALSE(r->empty());
  EXPECT_NEAR((*r)[0].box.cy, 40.0 / (40.0 + 80.0), 1e-6);  // 80x40
}

TEST_F(Gdino, APortraitFrameOnALandscapeCanvasIsShrunkToFit) {
  const std::vector<std::string> q = {"bright ball"};
  auto r = det_->detect(solid(48, 64, 0, 0, 0), q);  // upstream: 48x64, taller than the canvas
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_FALSE(r->empty());
  EXPECT_NEAR((*r)[0].box.cy, 48.0 / (48.0 + 36.0), 1e-6);  // 36x48
}

TEST_F(Gdino, PhrasesBelowTextThresholdAreDroppedEvenWhenTheBoxIsKept) {
  // "faint cube": faint 0.2 and cube 0.05 are under text_threshold 0.25; only the "." (0.5)
  // is above box_threshold, and a "." belongs to no phrase's words.
  const std::vector<std::string> q = {"faint cube", "bright ball"};
  auto r = det_->detect(solid(64, 48, 0, 0, 0), q);
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(with_label(*r, "faint cube").empty());
  EXPECT_EQ(with_label(*r, "bright ball").size(), 3U);
}

TEST(GdinoThresholds, LowerTextThresholdLetsFaintPhrasesThrough) {
  auto cfg = tiny_config();
  cfg.post.text_threshold = 0.15;
  auto d = GdinoDetector::create(cfg).value();
  const std::vector<std::string> q = {"faint cube"};
  auto r = d->detect(solid(64, 48, 0, 0, 0), q);
  ASSERT_TRUE(r.ok());
  ASSERT_EQ(r->size(), 3U);
  EXPECT_NEAR((*r)[0].logit, 0.5, 1e-6);
}

TEST(GdinoThresholds, BoxThresholdAboveEveryTokenDropsEverything) {
  auto cfg = tiny_config();
  cfg.post.box_threshold = 0.95;
  auto d = GdinoDetector::create(cfg).value();
  const std::vector<std::string> q = {"bright ball"};
  auto r = d->detect(solid(64, 48, 0, 0, 0), q);
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->empty());
}

TEST(GdinoThresholds, FixedTextLengthPadsWithoutChangingResults) {
  auto cfg = tiny_config();
  cfg.text_length = 32;
  auto padded = GdinoDetector::create(cfg).value();
  auto plain = GdinoDetector::create(tiny_config()).value();
  const std::vector<std::string> q = {"dim cube", "bright ball"};
  const auto img = solid(64, 48, 0, 0, 0);
  auto a = padded->detect(img, q);
  auto b = plain->detect(img, q);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(*a, *b);
}

TEST(GdinoThresholds, PerLabelNmsMergesOverlappingSlots) {
  auto cfg = tiny_config();
  cfg.post.nms_iou = 0.5;
  auto d = GdinoDetector::create(cfg).value();
  const std::vector<std::string> q = {"dim cube", "bright ball"};
  // A white image makes every box ~0.93 wide: the 3 slots of a phrase overlap heavily.
  auto r = d->detect(solid(64, 48, 255, 255, 255), q);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(with_label(*r, "dim cube").size(), 1U);
  EXPECT_EQ(with_label(*r, "bright ball").size(), 1U);
}

TEST(GdinoLoad, MissingModelFileIsNamed) {
  auto cfg = tiny_config();
  cfg.model = kDir / "no_such_model.pt";
  auto d = GdinoDetector::create(cfg);
  ASSERT_FALSE(d.ok());
  EXPECT_EQ(d.error().code, ErrorCode::kNotFound);
  EXPECT_NE(d.error().message.find("no_such_model.pt"), std::string::npos);
}

TEST(GdinoLoad, MissingModelIsReportedRatherThanTheVocabLookedForBesideIt) {
  auto cfg = tiny_config();
  cfg.model = "/missing.pt";
  cfg.vocab = "/vocab.txt";  // where grasp-host looks by default: next to the model
  auto d = GdinoDetector::create(cfg);
  ASSERT_FALSE(d.ok());
  EXPECT_EQ(d.error().code, ErrorCode::kNotFound);
  EXPECT_NE(d.error().message.find("/missing.pt"), std::string::npos) << d.error().message;
  EXPECT_EQ(d.error().message.find("vocab"), std::string::npos) << d.error().message;
}

TEST(GdinoLoad, CorruptModelFileIsNamed) {
  const auto path = std::filesystem::temp_directory_path() / "grasp_corrupt_model.pt";
  {
    std::ofstream out(path, std::ios::binary);
    out << "PK\x03\x04 this is not a TorchScript archive";
  }
  auto cfg = tiny_config();
  cfg.model = path;
  auto d = GdinoDetector::create(cfg);
  std::filesystem::remove(path);
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.error().message.find("grasp_corrupt_model.pt"), std::string::npos);
  EXPECT_NE(d.error().message.find("TorchScript"), std::string::npos);
}

TEST(GdinoLoad, MissingInputIsAWrongSignature) {
  auto cfg = tiny_config();
  cfg.model = kDir / "tiny_gdino_missing_input.pt";
  auto d = GdinoDetector::create(cfg);
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.error().message.find("wrong signature"), std::string::npos);
  EXPECT_NE(d.error().message.find("img_mask"), std::string::npos);
}

TEST(GdinoLoad, WrongOutputShapeIsCaughtByTheDryRun) {
  auto cfg = tiny_config();
  cfg.model = kDir / "tiny_gdino_wrong_outputs.pt";
  auto d = GdinoDetector::create(cfg);
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.error().message.find("wrong signature"), std::string::npos);
  EXPECT_NE(d.error().message.find("[1,900,3]"), std::string::npos);
}

TEST(GdinoLoad, VocabWithoutClsIsNamed) {
  auto cfg = tiny_config();
  cfg.vocab = kDir / "vocab_no_cls.txt";
  auto d = GdinoDetector::create(cfg);
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.error().message.find("vocab_no_cls.txt"), std::string::npos);
  EXPECT_NE(d.error().message.find("[CLS]"), std::string::npos);
}

TEST(GdinoLoad, CudaWithoutCudaIsAClearError) {
  auto cfg = tiny_config();
  cfg.device = "cuda";
  auto d = GdinoDetector::create(cfg);
  if (d.ok()) return;  // a machine with CUDA: loading on it is the correct behaviour
  EXPECT_NE(d.error().message.find("cuda"), std::string::npos);
}

TEST_F(Gdino, TooManyQueriesForTheTextLengthIsAnError) {
  std::vector<std::string> q(140, "bright ball");  // 140 * 3 + 2 tokens > 256
  auto r = det_->detect(solid(64, 48, 0, 0, 0), q);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("at most 256"), std::string::npos);
}

}  // namespace
}  // namespace grasp::perception

namespace grasp::perception {
namespace {

GdinoConfig batch_config(std::size_t max_batch) {
  auto c = tiny_config();
  c.text_length = 32;
  c.max_batch = max_batch;
  return c;
}

TEST(GdinoBatch, ABatchAnswersEachFrameAsDetectDoesAlone) {
  auto batched = GdinoDetector::create(batch_config(3)).value();
  auto single = GdinoDetector::create(batch_config(1)).value();
  EXPECT_EQ(batched->max_batch(), 3u);
  EXPECT_EQ(single->max_batch(), 1u);
  // Different sizes, colours and queries per frame; 5 frames = a batch of 3 and one of 2.
  const std::vector<image::RgbImage> imgs = {solid(64, 48, 200, 10, 10), solid(48, 64, 10, 10, 200),
                                             solid(80, 40, 0, 0, 0), solid(64, 48, 90, 90, 90),
                                             solid(32, 32, 250, 250, 0)};
  const std::vector<std::vector<std::string>> qs = {{"dim cube", "bright ball"},
                                                    {"bright ball"},
                                                    {"faint things", "dim cube", "red cube"},
                                                    {"bright cube"},
                                                    {"dim ball"}};
  std::vector<const image::RgbImage*> ptrs;
  std::vector<std::span<const std::string>> spans;
  for (std::size_t i = 0; i < imgs.size(); ++i) {
    ptrs.push_back(&imgs[i]);
    spans.emplace_back(qs[i]);
  }
  const auto got = batched->detect_batch(ptrs, spans);
  ASSERT_EQ(got.size(), imgs.size());
  for (std::size_t i = 0; i < imgs.size(); ++i) {
    auto alone = single->detect(imgs[i], qs[i]);
    ASSERT_TRUE(alone.ok()) << alone.error().message;
    ASSERT_TRUE(got[i].ok()) << got[i].error().message;
    EXPECT_FALSE(got[i]->empty()) << "frame " << i;
    EXPECT_EQ(*got[i], *alone) << "frame " << i;
  }
}

TEST(GdinoBatch, AFrameThatCannotBePreparedFailsAloneInItsBatch) {
  auto batched = GdinoDetector::create(batch_config(4)).value();
  const auto good = solid(64, 48, 200, 10, 10);
  const image::RgbImage invalid;
  const std::vector<std::string> q = {"bright ball"};
  const std::vector<const image::RgbImage*> ptrs = {&good, &invalid, &good};
  const std::vector<std::span<const std::string>> spans(3, std::span<const std::string>(q));
  const auto got = batched->detect_batch(ptrs, spans);
  ASSERT_EQ(got.size(), 3u);
  ASSERT_TRUE(got[0].ok() && got[2].ok());
  EXPECT_FALSE(got[1].ok());
  EXPECT_EQ(*got[0], *batched->detect(good, q));
  EXPECT_EQ(*got[2], *got[0]);
}

TEST(GdinoBatch, AModelWithoutABatchDimensionIsANamedErrorWhenBatchingIsAsked) {
  auto c = batch_config(2);
  c.model = kDir / "tiny_gdino_batch1.pt";
  auto d = GdinoDetector::create(c);
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.error().message.find("gdino.max_batch"), std::string::npos) << d.error().message;
  EXPECT_NE(d.error().message.find("does not take a batch of 2"), std::string::npos) << d.error().message;
  c.max_batch = 1;
  EXPECT_TRUE(GdinoDetector::create(c).ok());
}

TEST(GdinoBatch, BatchingNeedsAFixedTextLength) {
  auto c = batch_config(2);
  c.text_length = 0;
  auto d = GdinoDetector::create(c);
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.error().message.find("gdino.max_batch: batching needs a fixed gdino.text_length"), std::string::npos);
}

}  // namespace
}  // namespace grasp::perception
