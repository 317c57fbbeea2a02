#include "grasp/perception/gdino_text.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "test_vocab.hpp"

namespace grasp::perception {
namespace {

using testing::small_tokenizer;
using Ids = std::vector<std::int64_t>;

// Vocab ids: [PAD]=0 [UNK]=1 [CLS]=2 [SEP]=3 "."=4 pink=8 bottle=9 blue=10 objects=11 red=19.
const std::vector<std::string> kQueries = {"pink bottle", "blue objects", "red"};

std::vector<std::uint8_t> row(const EncodedCaption& c, std::size_t r) {
  return {c.text_token_mask.begin() + static_cast<std::ptrdiff_t>(r * c.length),
          c.text_token_mask.begin() + static_cast<std::ptrdiff_t>((r + 1) * c.length)};
}

TEST(GdinoCaption, CaptionJoinsQueriesWithPeriods) {
  EXPECT_EQ(make_caption(kQueries), "pink bottle . blue objects . red .");
}

TEST(GdinoCaption, InputIdsAreClsPhrasesWithPeriodsAndSep) {
  const auto tok = small_tokenizer();
  auto c = encode_caption(tok, kQueries);
  ASSERT_TRUE(c.ok()) << c.error().message;
  EXPECT_EQ(c->input_ids, (Ids{2, 8, 9, 4, 10, 11, 4, 19, 4, 3}));
  EXPECT_EQ(c->length, 10U);
  EXPECT_EQ(c->token_type_ids, Ids(10, 0));
  EXPECT_EQ(c->attention_mask, std::vector<std::uint8_t>(10, 1));
}

TEST(GdinoCaption, PositionIdsRestartInEachPhrase) {
  const auto tok = small_tokenizer();
  auto c = encode_caption(tok, kQueries).value();
  EXPECT_EQ(c.position_ids, (Ids{0, 0, 1, 2, 0, 1, 2, 0, 1, 0}));
}

TEST(GdinoCaption, TextMaskIsBlockDiagonalWithClosingPeriodInItsPhrase) {
  const auto tok = small_tokenizer();
  auto c = encode_caption(tok, kQueries).value();
  using R = std::vector<std::uint8_t>;
  EXPECT_EQ(row(c, 0), (R{1, 0, 0, 0, 0, 0, 0, 0, 0, 0}));  // [CLS] alone
  EXPECT_EQ(row(c, 1), (R{0, 1, 1, 1, 0, 0, 0, 0, 0, 0}));  // pink -> pink bottle .
  EXPECT_EQ(row(c, 3), (R{0, 1, 1, 1, 0, 0, 0, 0, 0, 0}));  // its "."
  EXPECT_EQ(row(c, 5), (R{0, 0, 0, 0, 1, 1, 1, 0, 0, 0}));  // objects
  EXPECT_EQ(row(c, 7), (R{0, 0, 0, 0, 0, 0, 0, 1, 1, 0}));  // red
  EXPECT_EQ(row(c, 9), (R{0, 0, 0, 0, 0, 0, 0, 0, 0, 1}));  // [SEP] alone
}

TEST(GdinoCaption, PhraseSpansCoverWordPiecesOnly) {
  const auto tok = small_tokenizer();
  auto c = encode_caption(tok, kQueries).value();
  ASSERT_EQ(c.phrases.size(), 3U);
  EXPECT_EQ(c.phrases[0].begin, 1U);
  EXPECT_EQ(c.phrases[0].end, 3U);
  EXPECT_EQ(c.phrases[2].begin, 7U);
  EXPECT_EQ(c.phrases[2].end, 8U);
  EXPECT_EQ(c.phrase_of_token, (std::vector<std::int32_t>{-1, 0, 0, -1, 1, 1, -1, 2, -1, -1}));
}

TEST(GdinoCaption, PaddingIsMaskedAndIdentity) {
  const auto tok = small_tokenizer();
  CaptionOptions opt;
  opt.pad_to = 12;
  auto c = encode_caption(tok, kQueries, opt).value();
  EXPECT_EQ(c.length, 12U);
  EXPECT_EQ(c.real_tokens, 10U);
  EXPECT_EQ(c.input_ids[10], tok.pad_id());
  EXPECT_EQ(c.attention_mask[9], 1);
  EXPECT_EQ(c.attention_mask[10], 0);
  EXPECT_EQ(c.attention_mask[11], 0);
  EXPECT_EQ(row(c, 11), (std::vector<std::uint8_t>{0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1}));
  EXPECT_EQ(c.position_ids[11], 0);
}

TEST(GdinoCaption, TooLongCaptionIsAnErrorNotATruncation) {
  const auto tok = small_tokenizer();
  CaptionOptions opt;
  opt.max_length = 9;
  auto c = encode_caption(tok, kQueries, opt);
  ASSERT_FALSE(c.ok());
  EXPECT_NE(c.error().message.find("10 tokens"), std::string::npos);
  CaptionOptions fixed;
  fixed.pad_to = 8;
  EXPECT_FALSE(encode_caption(tok, kQueries, fixed).ok());
}

TEST(GdinoCaption, EmptyOrPunctuationQueriesAreRejected) {
  const auto tok = small_tokenizer();
  EXPECT_FALSE(encode_caption(tok, std::vector<std::string>{}).ok());
  EXPECT_FALSE(encode_caption(tok, std::vector<std::string>{"red", "  "}).ok());
  EXPECT_FALSE(encode_caption(tok, std::vector<std::string>{"red . blue"}).ok());
}

// Post-processing against hand-built logits: 4 query slots over the caption above.
class GdinoPost : public ::testing::Test {
 protected:
  static float logit(double p) { return static_cast<float>(std::log(p / (1 - p))); }
  void SetUp() override {
    caption = encode_caption(tok, kQueries).value();
    stride = 12;  // wider than L, as the real model's 256
    logits.assign(4 * stride, logit(0.01));
    boxes.assign(std::size_t{4} * 4, 0.1F);  // 4 slots of [cx, cy, w, h]
    for (std::size_t q = 0; q < 4; ++q) boxes[q * 4] = 0.1F + 0.2F * static_cast<float>(q);  // distinct cx per slot
  }
  void set(int q, std::size_t t, double p) { logits[q * stride + t] = logit(p); }
  std::vector<Detection> run(PostprocessOptions opt = {}) {
    return postprocess(logits, stride, boxes, 4, caption, kQueries, opt);
  }
  WordPieceTokenizer tok = small_tokenizer();
  EncodedCaption caption;
  std::size_t stride = 0;
  std::vector<float> logits, boxes;
};

TEST_F(GdinoPost, LabelIsThePhraseHoldingTheStrongestCountedToken) {
  set(0, 2, 0.8);  // "bottle" (second token of "pink bottle"): first-token-only would miss it
  set(1, 5, 0.6);  // "objects"
  set(1, 1, 0.3);  // and "pink" weakly: still "blue objects"
  const auto d = run();
  ASSERT_EQ(d.size(), 2U);
  EXPECT_EQ(d[0].label, "pink bottle");
  EXPECT_NEAR(d[0].logit, 0.8, 1e-6);
  EXPECT_NEAR(d[0].box.cx, 0.1, 1e-6);
  EXPECT_EQ(d[1].label, "blue objects");
  EXPECT_NEAR(d[1].box.cx, 0.3, 1e-6);
}

TEST_F(GdinoPost, DetectionsKeepQuerySlotOrderNotLogitOrder) {
  set(0, 7, 0.5);  // "red", weaker, in the earlier slot
  set(1, 7, 0.9);
  set(2, 4, 0.7);  // "blue"
  const auto d = run();
  ASSERT_EQ(d.size(), 3U);
  EXPECT_NEAR(d[0].logit, 0.5, 1e-6);
  EXPECT_NEAR(d[1].logit, 0.9, 1e-6);
  EXPECT_NEAR(d[2].logit, 0.7, 1e-6);
}

TEST_F(GdinoPost, MaxDetectionsKeepsTheHighestLogitsInSlotOrder) {
  set(0, 7, 0.9);
  set(1, 7, 0.5);
  set(2, 4, 0.7);
  PostprocessOptions opt;
  opt.max_detections = 2;
  const auto d = run(opt);
  ASSERT_EQ(d.size(), 2U);
  EXPECT_NEAR(d[0].logit, 0.9, 1e-6);
  EXPECT_NEAR(d[0].box.cx, 0.1, 1e-6);
  EXPECT_NEAR(d[1].logit, 0.7, 1e-6);
  EXPECT_NEAR(d[1].box.cx, 0.5, 1e-6);
}

TEST_F(GdinoPost, SlotsAtOrBelowBoxThresholdAreDropped) {
  set(0, 7, 0.34);
  set(1, 7, 0.36);
  const auto d = run();
  ASSERT_EQ(d.size(), 1U);
  EXPECT_EQ(d[0].label, "red");
  EXPECT_NEAR(d[0].box.cx, 0.3, 1e-6);
}

TEST_F(GdinoPost, SlotLitOnlyOnSpecialTokensIsDropped) {
  set(0, 3, 0.9);  // the "." of phrase 0
  set(0, 1, 0.2);  // "pink" below text_threshold
  EXPECT_TRUE(run().empty());
  PostprocessOptions opt;
  opt.text_threshold = 0.15;  // now "pink" counts
  const auto d = run(opt);
  ASSERT_EQ(d.size(), 1U);
  EXPECT_EQ(d[0].label, "pink bottle");
  EXPECT_NEAR(d[0].logit, 0.9, 1e-6);  // score = the slot's max prob
}

TEST_F(GdinoPost, ColumnsBeyondTheCaptionAreIgnored) {
  set(0, 11, 0.99);  // past L = 10
  EXPECT_TRUE(run().empty());
}

TEST_F(GdinoPost, PerLabelNmsKeepsTheHighestOfOverlappingBoxes) {
  for (int q = 0; q < 3; ++q) {
    boxes[q * 4 + 0] = 0.5F;
    boxes[q * 4 + 1] = 0.5F;
    boxes[q * 4 + 2] = 0.3F;
    boxes[q * 4 + 3] = 0.3F;
  }
  set(0, 7, 0.6);
  set(1, 7, 0.9);
  set(2, 4, 0.7);  // same box, other label: survives
  EXPECT_EQ(run().size(), 3U);
  PostprocessOptions opt;
  opt.nms_iou = 0.5;
  const auto d = run(opt);
  ASSERT_EQ(d.size(), 2U);
  EXPECT_EQ(d[0].label, "red");
  EXPECT_NEAR(d[0].logit, 0.9, 1e-6);
  EXPECT_EQ(d[1].label, "blue objects");
}

}  // namespace
}  // namespace grasp::perception
