#include "grasp/perception/embedded_detector.hpp"

#include <gtest/gtest.h>

#include <algorithm>

#include <malloc.h>

#include <opencv2/imgproc.hpp>

#include "grasp/image/jpeg.hpp"
#include "synth.hpp"

namespace grasp::perception {
namespace {

using testing::lighting_and_noise;
using testing::shaded_ball;
using testing::table;
using testing::to_rgb_image;

struct Fixture {
  std::vector<std::string> warnings;
  std::unique_ptr<EmbeddedDetector> det;
  explicit Fixture(EmbeddedDetectorConfig cfg = {}) {
    cfg.on_warning = [this](std::string_view w) { warnings.emplace_back(w); };
    if (!cfg.on_note) cfg.on_note = [](std::string_view) {};
    if (!cfg.on_repeat_note) cfg.on_repeat_note = [](std::string_view) {};
    if (!cfg.note_once) cfg.note_once = std::make_shared<NoteOnce>();  // not the process's: tests stay independent
    det = EmbeddedDetector::create(cfg).value();
  }
  std::vector<Detection> run(const image::RgbImage& img, std::vector<std::string> q) {
    auto r = det->detect(img, q);
    EXPECT_TRUE(r.ok());
    return r.ok() ? std::move(r).value() : std::vector<Detection>{};
  }
};

// The simulator's kind of frame: a red cube, a blue ball, a green bottle, a small yellow
// cube on a grey table, with a left-to-right lighting gradient and sensor noise.
image::RgbImage sim_frame(std::uint32_t seed, double noise = 6.0) {
  cv::Mat m = table(640, 480);
  cv::rectangle(m, cv::Rect(100, 300, 80, 80), {200, 30, 30}, cv::FILLED);   // red cube
  cv::circle(m, {400, 340}, 45, {30, 60, 200}, cv::FILLED, cv::LINE_AA);     // blue ball
  cv::rectangle(m, cv::Rect(520, 180, 40, 120), {40, 170, 60}, cv::FILLED);  // green bottle
  cv::rectangle(m, cv::Rect(250, 120, 24, 24), {230, 210, 40}, cv::FILLED);  // small yellow cube
  lighting_and_noise(m, noise, seed);
  return to_rgb_image(m);
}

// The detection the highest-logit selector would take (detections come in scan order).
const Detection& strongest(const std::vector<Detection>& d) {
  return *std::max_element(d.begin(), d.end(),
                           [](const Detection& a, const Detection& b) { return a.logit < b.logit; });
}

void expect_box_near(const Box& b, double cx, double cy, double w, double h, double tol = 0.02) {
  EXPECT_NEAR(b.cx, cx, tol);
  EXPECT_NEAR(b.cy, cy, tol);
  EXPECT_NEAR(b.w, w, tol + 0.01);
  EXPECT_NEAR(b.h, h, tol + 0.01);
}

TEST(EmbeddedDetector, FindsColouredPrimitivesOnANoisyTable) {
  Fixture f;
  const auto d = f.run(sim_frame(1), {"red cube", "blue ball", "green bottle"});
  ASSERT_EQ(d.size(), 3U);
  for (const auto& x : d) {
    EXPECT_GE(x.logit, 0.0);
    EXPECT_LE(x.logit, 1.0);
    if (x.label == "red cube")
      expect_box_near(x.box, 140.0 / 640, 340.0 / 480, 80.0 / 640, 80.0 / 480);
    else if (x.label == "blue ball")
      expect_box_near(x.box, 400.0 / 640, 340.0 / 480, 90.0 / 640, 90.0 / 480);
    else if (x.label == "green bottle")
      expect_box_near(x.box, 540.0 / 640, 240.0 / 480, 40.0 / 640, 120.0 / 480);
    else
      ADD_FAILURE() << "label outside the query set: " << x.label;
  }
  EXPECT_TRUE(f.warnings.empty());
}

TEST(EmbeddedDetector, DetectionsComeInQueryOrderNotByLogit) {
  Fixture f;
  const std::vector<std::string> q = {"yellow", "green", "red", "blue"};
  const auto d = f.run(sim_frame(2), q);
  ASSERT_EQ(d.size(), 4U);
  for (std::size_t i = 0; i < d.size(); ++i) EXPECT_EQ(d[i].label, q[i]);
}

TEST(EmbeddedDetector, OneQuerysDetectionsComeInScanOrderNotByLogit) {
  cv::Mat m = table(640, 480);
  cv::circle(m, {520, 90}, 40, {200, 30, 30}, cv::FILLED, cv::LINE_AA);    // top right: a disc, fill ~0.8
  cv::rectangle(m, cv::Rect(80, 300, 90, 90), {200, 30, 30}, cv::FILLED);  // bottom left: a full square
  lighting_and_noise(m, 3.0, 30);
  Fixture f;
  const auto d = f.run(to_rgb_image(m), {"red things"});
  ASSERT_EQ(d.size(), 2U);
  EXPECT_NEAR(d[0].box.cy, 90.0 / 480, 0.02) << "the blob whose first pixel comes first in the scan";
  EXPECT_NEAR(d[1].box.cy, 345.0 / 480, 0.02);
  EXPECT_LT(d[0].logit, d[1].logit) << "so first-match and highest-logit selection differ on this frame";
}

TEST(EmbeddedDetector, MaxPerQueryKeepsTheHighestLogitsInScanOrder) {
  cv::Mat m = table(640, 480);
  cv::circle(m, {100, 80}, 30, {200, 30, 30}, cv::FILLED, cv::LINE_AA);     // weaker (a disc)
  cv::rectangle(m, cv::Rect(300, 200, 60, 60), {200, 30, 30}, cv::FILLED);  // stronger (squares)
  cv::rectangle(m, cv::Rect(450, 350, 60, 60), {200, 30, 30}, cv::FILLED);
  lighting_and_noise(m, 3.0, 31);
  EmbeddedDetectorConfig cfg;
  cfg.max_per_query = 2;
  Fixture f(cfg);
  const auto d = f.run(to_rgb_image(m), {"red things"});
  ASSERT_EQ(d.size(), 2U);
  EXPECT_NEAR(d[0].box.cx, 330.0 / 640, 0.02);
  EXPECT_NEAR(d[1].box.cx, 480.0 / 640, 0.02);
}

TEST(EmbeddedDetector, LabelsAreExactlyTheQueryStrings) {
  Fixture f;
  const auto d = f.run(sim_frame(3), {"  Blue Objects!"});
  ASSERT_EQ(d.size(), 1U);
  EXPECT_EQ(d[0].label, "  Blue Objects!");
}

TEST(EmbeddedDetector, UngroundableQueryWarnsOncePerQueryAndDetectsNothing) {
  Fixture f;
  for (std::uint32_t i = 0; i < 3; ++i) {
    const auto d = f.run(sim_frame(10 + i), {"letter T", "blue objects", "bubble wrap"});
    ASSERT_EQ(d.size(), 1U);
    EXPECT_EQ(d[0].label, "blue objects");
  }
  ASSERT_EQ(f.warnings.size(), 2U);
  EXPECT_NE(f.warnings[0].find("letter T"), std::string::npos);
  EXPECT_NE(f.warnings[0].find("GroundingDINO"), std::string::npos);
  EXPECT_NE(f.warnings[1].find("bubble wrap"), std::string::npos);
}

TEST(EmbeddedDetector, ShapeWordsFilterByGeometry) {
  cv::Mat m = table(640, 480);
  cv::rectangle(m, cv::Rect(80, 200, 90, 90), {200, 30, 30}, cv::FILLED);    // red block
  cv::circle(m, {330, 245}, 45, {200, 30, 30}, cv::FILLED, cv::LINE_AA);     // red ball
  cv::rectangle(m, cv::Rect(500, 150, 40, 150), {200, 30, 30}, cv::FILLED);  // red bottle
  lighting_and_noise(m, 5.0, 4);
  const auto img = to_rgb_image(m);
  Fixture f;
  auto only = [&](const std::string& q) {
    const auto d = f.run(img, {q});
    EXPECT_EQ(d.size(), 1U) << q;
    return d.empty() ? 0.0 : d[0].box.cx;
  };
  EXPECT_NEAR(only("red blocks"), 125.0 / 640, 0.02);
  EXPECT_NEAR(only("red ball"), 330.0 / 640, 0.02);
  EXPECT_NEAR(only("red stick"), 520.0 / 640, 0.02);
  // A bottle seen from above is a disc, so "bottle" rejects nothing compact; the elongated
  // bottle still ranks first.
  const auto bottles = f.run(img, {"red bottle"});
  ASSERT_FALSE(bottles.empty());
  EXPECT_NEAR(strongest(bottles).box.cx, 520.0 / 640, 0.02);
  EXPECT_EQ(f.run(img, {"red things"}).size(), 3U);
}

TEST(EmbeddedDetector, SizeWordsFilterByArea) {
  cv::Mat m = table(640, 480);
  cv::rectangle(m, cv::Rect(60, 60, 30, 30), {30, 60, 200}, cv::FILLED);      // 0.3 % of the frame
  cv::rectangle(m, cv::Rect(300, 200, 200, 160), {30, 60, 200}, cv::FILLED);  // 10 %
  lighting_and_noise(m, 5.0, 5);
  const auto img = to_rgb_image(m);
  Fixture f;
  const auto small = f.run(img, {"small blue block"});
  ASSERT_EQ(small.size(), 1U);
  EXPECT_LT(small[0].box.area(), 0.01);
  const auto large = f.run(img, {"big blue block"});
  ASSERT_EQ(large.size(), 1U);
  EXPECT_GT(large[0].box.area(), 0.05);
}

TEST(EmbeddedDetector, SeveralColoursInOneQueryAreAUnion) {
  Fixture f;
  const auto d = f.run(sim_frame(6), {"red or blue toys"});
  EXPECT_EQ(d.size(), 2U);
}

TEST(EmbeddedDetector, HeavyNoiseAndDimLightStillFindTheObjects) {
  cv::Mat m = table(640, 480);
  cv::rectangle(m, cv::Rect(100, 300, 80, 80), {200, 30, 30}, cv::FILLED);
  cv::circle(m, {400, 340}, 45, {30, 60, 200}, cv::FILLED, cv::LINE_AA);
  lighting_and_noise(m, 14.0, 7, 0.5, 0.8);  // dim, noisy
  Fixture f;
  const auto d = f.run(to_rgb_image(m), {"red cube", "blue ball"});
  EXPECT_EQ(d.size(), 2U);
}

// A photo-like scene: wall and table, a shaded glossy pink bottle with a highlight, a yellow
// tape roll (an annulus), a brown box, clutter of grey objects, blur and JPEG q75.
image::RgbImage photo_scene() {
  cv::Mat m(480, 640, CV_8UC3);
  cv::rectangle(m, cv::Rect(0, 0, 640, 200), {215, 218, 222}, cv::FILLED);    // wall
  cv::rectangle(m, cv::Rect(0, 200, 640, 280), {120, 118, 115}, cv::FILLED);  // table
  // Pink bottle: body + neck, shaded left to right, with a specular stripe.
  for (int x = 0; x < 60; ++x) {
    const double s = 0.75 + 0.35 * std::sin(3.14159 * x / 60.0);
    cv::line(m, {150 + x, 220}, {150 + x, 380}, cv::Scalar(240, 120, 170) * s);
  }
  cv::rectangle(m, cv::Rect(168, 190, 24, 30), {230, 115, 165}, cv::FILLED);
  cv::line(m, {165, 230}, {165, 370}, {250, 235, 240}, 3);
  // Yellow tape roll: annulus.
  cv::circle(m, {380, 320}, 50, {235, 200, 30}, 22);
  // Brown cardboard box.
  cv::rectangle(m, cv::Rect(480, 240, 110, 90), {140, 95, 55}, cv::FILLED);
  // Grey clutter: a mug and a can.
  cv::circle(m, {300, 420}, 25, {90, 90, 92}, cv::FILLED);
  cv::rectangle(m, cv::Rect(40, 330, 40, 70), {170, 172, 175}, cv::FILLED);
  lighting_and_noise(m, 4.0, 11, 0.85, 1.05);
  cv::GaussianBlur(m, m, {5, 5}, 1.2);
  const auto jpg = image::encode_jpeg(to_rgb_image(m), 75).value();
  auto dec = image::JpegDecoder::create().value();
  image::RgbImage out;
  EXPECT_TRUE(dec.decode(jpg, out).ok());
  return out;
}

TEST(EmbeddedDetector, GroundsColouredObjectsInAPhotoLikeScene) {
  const auto img = photo_scene();
  Fixture f;
  const auto d = f.run(img, {"pink bottle", "yellow tape", "brown box"});
  int pink = 0, yellow = 0, brown = 0;
  for (const auto& x : d) {
    if (x.label == "pink bottle") {
      ++pink;
      EXPECT_NEAR(x.box.cx, 180.0 / 640, 0.03);
      EXPECT_NEAR(x.box.cy, 285.0 / 480, 0.04);
    } else if (x.label == "yellow tape") {
      ++yellow;
      EXPECT_NEAR(x.box.cx, 380.0 / 640, 0.03);
      EXPECT_NEAR(x.box.w, 122.0 / 640, 0.03);
    } else if (x.label == "brown box") {
      ++brown;
      EXPECT_NEAR(x.box.cx, 535.0 / 640, 0.03);
    }
  }
  EXPECT_EQ(pink, 1);
  EXPECT_EQ(yellow, 1);
  EXPECT_EQ(brown, 1);
}

TEST(EmbeddedDetector, NeutralSceneYieldsNoColourDetections) {
  cv::Mat m = table(640, 480);
  cv::circle(m, {300, 240}, 40, {90, 90, 92}, cv::FILLED);
  lighting_and_noise(m, 8.0, 12);
  Fixture f;
  EXPECT_TRUE(f.run(to_rgb_image(m), {"red", "blue", "green", "yellow", "pink", "purple", "orange"}).empty());
}

// A flat mid-grey table, as the experiments use, with sensor noise but no gradient (the sim's
// flat shading): the table is one tone.
cv::Mat flat_grey_table(const cv::Scalar& rgb = {150, 152, 150}) { return table(640, 480, rgb); }

TEST(EmbeddedDetector, MetalOnAGreyTableIsFoundAndTheTableIsNot) {
  cv::Mat m = flat_grey_table();
  cv::rectangle(m, cv::Rect(200, 150, 60, 160), {186, 190, 198}, cv::FILLED);  // a silver can from the side
  cv::circle(m, {470, 330}, 40, {170, 174, 182}, cv::FILLED);                  // a steel lid
  lighting_and_noise(m, 3.0, 21, 1.0, 1.0);
  std::vector<std::string> notes;
  EmbeddedDetectorConfig cfg;
  cfg.on_note = [&](std::string_view n) { notes.emplace_back(n); };
  Fixture f(cfg);
  for (int rep = 0; rep < 2; ++rep) {
    const auto d = f.run(to_rgb_image(m), {"metal things"});
    ASSERT_EQ(d.size(), 2U);
    std::vector<double> xs = {d[0].box.cx, d[1].box.cx};
    std::sort(xs.begin(), xs.end());
    EXPECT_NEAR(xs[0], 230.0 / 640, 0.02);
    EXPECT_NEAR(xs[1], 470.0 / 640, 0.02);
  }
  ASSERT_EQ(notes.size(), 1U) << "the background guard is reported once, not per frame";
  EXPECT_NE(notes[0].find("background"), std::string::npos);
  EXPECT_TRUE(f.warnings.empty());
}

TEST(EmbeddedDetector, GreyBackgroundNoteIsSaidOnceAcrossDetectorsSharingANoteOnce) {
  // An experiment creates one detector per episode; the note must not repeat at info level.
  cv::Mat m = flat_grey_table();
  cv::rectangle(m, cv::Rect(200, 150, 60, 160), {186, 190, 198}, cv::FILLED);
  lighting_and_noise(m, 3.0, 21, 1.0, 1.0);
  const image::RgbImage img = to_rgb_image(m);
  std::vector<std::string> notes, repeats;
  EmbeddedDetectorConfig cfg;
  cfg.on_note = [&](std::string_view n) { notes.emplace_back(n); };
  cfg.on_repeat_note = [&](std::string_view n) { repeats.emplace_back(n); };
  cfg.note_once = std::make_shared<NoteOnce>();
  for (int episode = 0; episode < 3; ++episode) {
    Fixture f(cfg);
    for (int frame = 0; frame < 2; ++frame) EXPECT_EQ(f.run(img, {"metal things"}).size(), 1U);
  }
  EXPECT_EQ(notes.size(), 1U) << "said at info level by the first detector only";
  EXPECT_EQ(repeats.size(), 2U) << "the later detectors say it once each, at debug level";
  // A detector with its own NoteOnce (another process, in effect) says it again.
  cfg.note_once = std::make_shared<NoteOnce>();
  Fixture other(cfg);
  other.run(img, {"metal things"});
  EXPECT_EQ(notes.size(), 2U);
}

TEST(EmbeddedDetector, GreyTableAloneIsNotMetal) {
  for (std::uint32_t seed = 0; seed < 3; ++seed) {
    cv::Mat m = flat_grey_table({140.0 + 10 * seed, 142.0 + 10 * seed, 140.0 + 10 * seed});
    lighting_and_noise(m, 4.0, 30 + seed, 1.0, 1.0);
    Fixture f;
    EXPECT_TRUE(f.run(to_rgb_image(m), {"metal things", "silver objects", "grey"}).empty()) << "seed " << seed;
  }
}

TEST(EmbeddedDetector, MetalOnAColouredTableNeedsNoGuard) {
  cv::Mat m = table(640, 480, {176, 128, 80});  // the sim's default wood-look table
  cv::rectangle(m, cv::Rect(300, 200, 50, 120), {186, 190, 198}, cv::FILLED);
  lighting_and_noise(m, 3.0, 22);
  std::vector<std::string> notes;
  EmbeddedDetectorConfig cfg;
  cfg.on_note = [&](std::string_view n) { notes.emplace_back(n); };
  Fixture f(cfg);
  const auto d = f.run(to_rgb_image(m), {"steel"});
  ASSERT_EQ(d.size(), 1U);
  EXPECT_NEAR(d[0].box.cx, 325.0 / 640, 0.02);
  EXPECT_TRUE(notes.empty()) << "no grey surface in view: nothing was rejected as background";
}

TEST(EmbeddedDetector, ColoursJoinedByAndMustShareOneBlob) {
  cv::Mat m = table(640, 480);
  // Black-and-yellow screwdriver handle: two touching bands; black-and-red next to it.
  cv::rectangle(m, cv::Rect(100, 200, 60, 40), {28, 28, 30}, cv::FILLED);
  cv::rectangle(m, cv::Rect(160, 200, 60, 40), {236, 200, 28}, cv::FILLED);
  cv::rectangle(m, cv::Rect(380, 200, 60, 40), {28, 28, 30}, cv::FILLED);
  cv::rectangle(m, cv::Rect(440, 200, 60, 40), {196, 32, 36}, cv::FILLED);
  cv::circle(m, {300, 400}, 40, {236, 200, 28}, cv::FILLED);  // yellow tape: yellow, no black
  lighting_and_noise(m, 4.0, 23, 0.95, 1.05);
  Fixture f;
  const auto both = f.run(to_rgb_image(m), {"black and yellow screwdriver"});
  ASSERT_EQ(both.size(), 1U);
  EXPECT_NEAR(both[0].box.cx, 160.0 / 640, 0.02);
  EXPECT_EQ(f.run(to_rgb_image(m), {"black or yellow things"}).size(), 3U);  // black, black+yellow, yellow
}

TEST(EmbeddedDetector, MagentaIsNotPinkAndLimeIsNotGreen) {
  cv::Mat m = table(640, 480);
  cv::rectangle(m, cv::Rect(80, 100, 120, 24), {206, 28, 156}, cv::FILLED);   // magenta marker
  cv::rectangle(m, cv::Rect(80, 300, 120, 26), {240, 128, 170}, cv::FILLED);  // pink highlighter
  cv::circle(m, {450, 150}, 30, {150, 218, 40}, cv::FILLED);                  // lime handle
  cv::circle(m, {450, 350}, 40, {122, 190, 62}, cv::FILLED);                  // green apple
  lighting_and_noise(m, 3.0, 24, 0.95, 1.05);
  Fixture f;
  const auto magenta = f.run(to_rgb_image(m), {"magenta marker"});
  ASSERT_EQ(magenta.size(), 1U);
  EXPECT_NEAR(magenta[0].box.cy, 112.0 / 480, 0.02);
  const auto lime = f.run(to_rgb_image(m), {"lime green scissors"});
  ASSERT_EQ(lime.size(), 1U);
  EXPECT_NEAR(lime[0].box.cy, 150.0 / 480, 0.02);
  EXPECT_EQ(f.run(to_rgb_image(m), {"green things"}).size(), 2U);  // green still covers both
}

TEST(EmbeddedDetector, PrismsAreLongBoxesAndBlocksAreNot) {
  cv::Mat m = table(640, 480);
  cv::rectangle(m, cv::Rect(80, 200, 200, 70), {120, 74, 38}, cv::FILLED);  // 9 x 3.5 cm prism from above
  cv::rectangle(m, cv::Rect(420, 190, 90, 90), {120, 74, 38}, cv::FILLED);  // 4.5 cm block
  lighting_and_noise(m, 3.0, 25, 0.95, 1.05);
  Fixture f;
  const auto prism = f.run(to_rgb_image(m), {"brown rectangular prism"});
  ASSERT_GE(prism.size(), 1U);
  EXPECT_NEAR(strongest(prism).box.cx, 180.0 / 640, 0.02) << "the long box ranks first";
  const auto block = f.run(to_rgb_image(m), {"brown block"});
  ASSERT_EQ(block.size(), 1U);
  EXPECT_NEAR(block[0].box.cx, 465.0 / 640, 0.02);
}

TEST(EmbeddedDetector, ShapeWordsDoNotRejectABlobCutByTheFrameEdge) {
  cv::Mat m = table(640, 480);
  // A bottle the claw is closing in on: a wedge reaching out of the bottom of the frame.
  std::vector<cv::Point> wedge = {{250, 300}, {420, 330}, {470, 479}, {200, 479}};
  cv::fillPoly(m, std::vector<std::vector<cv::Point>>{wedge}, {240, 128, 170});
  lighting_and_noise(m, 3.0, 26, 0.95, 1.05);
  Fixture f;
  const auto d = f.run(to_rgb_image(m), {"pink ball"});
  ASSERT_EQ(d.size(), 1U);
  EXPECT_GT(d[0].box.y_max(), 0.98);
  // The same wedge fully inside the frame is no ball.
  cv::Mat inner = table(640, 480);
  std::vector<cv::Point> inside = {{250, 200}, {420, 230}, {470, 380}, {200, 380}};
  cv::fillPoly(inner, std::vector<std::vector<cv::Point>>{inside}, {240, 128, 170});
  lighting_and_noise(inner, 3.0, 27, 0.95, 1.05);
  EXPECT_TRUE(f.run(to_rgb_image(inner), {"pink ball"}).empty());
}

TEST(EmbeddedDetector, HeapDoesNotGrowFrameAfterFrame) {
  cv::Mat m = flat_grey_table();
  cv::rectangle(m, cv::Rect(200, 150, 60, 160), {186, 190, 198}, cv::FILLED);
  cv::circle(m, {450, 300}, 40, {30, 60, 200}, cv::FILLED);
  lighting_and_noise(m, 3.0, 28, 1.0, 1.0);
  const auto img = to_rgb_image(m);
  Fixture f;
  const std::vector<std::string> q = {"blue objects", "metal things", "black and yellow screwdriver", "pink bottle"};
  // Warm-up: buffers reach their size, and one-off allocations (the once-per-detector log note,
  // OpenCV's worker pool, started lazily and later on a loaded machine) happen here.
  for (int i = 0; i < 50; ++i) ASSERT_TRUE(f.det->detect(img, q).ok());
  const std::size_t before = mallinfo2().uordblks;
  for (int i = 0; i < 400; ++i) ASSERT_TRUE(f.det->detect(img, q).ok());
  const std::size_t after = mallinfo2().uordblks;
  // A leak of even 40 bytes per frame exceeds this; a one-off allocation of a few KiB does not.
  EXPECT_LT(after, before + 16384) << "heap in use grew by " << (after - before) << " bytes over 400 frames";
}

TEST(EmbeddedDetector, InvalidImageIsAnError) {
  Fixture f;
  image::RgbImage bad;
  bad.width = 10;
  bad.height = 10;  // no pixels
  const std::vector<std::string> q = {"red"};
  EXPECT_FALSE(f.det->detect(bad, q).ok());
}

TEST(EmbeddedDetector, TinyImagesWork) {
  cv::Mat m = table(32, 24);
  cv::rectangle(m, cv::Rect(8, 8, 10, 10), {200, 30, 30}, cv::FILLED);
  Fixture f;
  EXPECT_EQ(f.run(to_rgb_image(m), {"red"}).size(), 1U);
}

TEST(EmbeddedDetector, ParsesColourShapeAndSizeWords) {
  const auto p = parse_query("Small red BALLS");
  EXPECT_TRUE(p.groundable);
  EXPECT_EQ(p.colours.size(), 1U);
  EXPECT_EQ(p.shape, QueryPlan::Shape::kRound);
  EXPECT_EQ(p.size, QueryPlan::Size::kSmall);
  EXPECT_TRUE(parse_query("metal things").groundable);
  EXPECT_FALSE(parse_query("letter T").groundable);
  EXPECT_EQ(parse_query("brown rectangular prism").shape, QueryPlan::Shape::kPrism);
  EXPECT_EQ(parse_query("pink bottle").shape, QueryPlan::Shape::kCylinder);
  // One object with both colours, versus a union.
  EXPECT_TRUE(parse_query("black and yellow screwdriver").all_colours);
  EXPECT_TRUE(parse_query("black & yellow screwdriver").all_colours);
  EXPECT_FALSE(parse_query("red or blue toys").all_colours);
  EXPECT_FALSE(parse_query("red and blue blocks").all_colours);
  // "lime green" is one shade, not lime-or-green.
  EXPECT_EQ(parse_query("lime green scissors").colours.size(), 1U);
  EXPECT_EQ(parse_query("lime green scissors").colours, parse_query("lime scissors").colours);
}

TEST(EmbeddedDetector, BadConfigIsRejected) {
  EmbeddedDetectorConfig c;
  c.work_width = 4;
  EXPECT_FALSE(EmbeddedDetector::create(c).ok());
}

}  // namespace
}  // namespace grasp::perception
