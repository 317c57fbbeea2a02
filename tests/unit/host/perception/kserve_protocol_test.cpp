// The KServe v2 protocol as values: request bodies (binary tensor extension), reply parsing
// (binary and JSON outputs), the metadata check against the GroundingDINO tensors, and the
// "kserve" config section.
#include <gtest/gtest.h>

#include <cstring>
#include <functional>
#include <nlohmann/json.hpp>

#include "grasp/perception/kserve_gdino.hpp"
#include "grasp/perception/kserve_protocol.hpp"
#include "test_vocab.hpp"

namespace grasp::perception {
namespace {

using kserve::Datatype;
using kserve::Failure;
using nlohmann::json;

std::string float_bytes(const std::vector<float>& v) {
  return {reinterpret_cast<const char*>(v.data()), v.size() * sizeof(float)};
}

TEST(KserveRequest, HeaderListsEveryInputWithItsBinarySizeAndTheBytesFollowInOrder) {
  const std::vector<float> img = {1.0F, 2.0F};
  const std::vector<std::int64_t> ids = {101, 102, 7};
  std::vector<kserve::InputView> in(2);
  in[0] = {"img", Datatype::kFp32, {1, 2}, {kserve::bytes_of(img)}};
  in[1] = {"input_ids", Datatype::kInt64, {1, 3}, {kserve::bytes_of(ids)}};
  const std::vector<std::string> outs = {"logits__0"};
  auto r = kserve::encode_infer_request(in, outs, "req-1");
  ASSERT_TRUE(r.ok()) << r.error().message;
  const json h = json::parse(r->body.substr(0, r->header_length));
  EXPECT_EQ(h["id"], "req-1");
  ASSERT_EQ(h["inputs"].size(), 2U);
  EXPECT_EQ(h["inputs"][0]["datatype"], "FP32");
  EXPECT_EQ(h["inputs"][0]["parameters"]["binary_data_size"], 8);
  EXPECT_EQ(h["inputs"][1]["shape"], json::array({1, 3}));
  EXPECT_EQ(h["inputs"][1]["parameters"]["binary_data_size"], 24);
  EXPECT_EQ(h["outputs"][0]["parameters"]["binary_data"], true);
  ASSERT_EQ(r->body.size(), r->header_length + 32);
  float f = 0;
  std::memcpy(&f, r->body.data() + r->header_length + 4, 4);
  EXPECT_EQ(f, 2.0F);
  std::int64_t last = 0;
  std::memcpy(&last, r->body.data() + r->header_length + 8 + 16, 8);
  EXPECT_EQ(last, 7);
}

TEST(KserveRequest, BytesThatDoNotMatchTheShapeAreRefusedBeforeSending) {
  const std::vector<float> img = {1.0F, 2.0F, 3.0F};
  std::vector<kserve::InputView> in = {{"img", Datatype::kFp32, {1, 2}, {kserve::bytes_of(img)}}};
  auto r = kserve::encode_infer_request(in, {}, "x");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kInternal);
}

TEST(KserveResponse, BinaryOutputsAreReadAfterTheHeader) {
  const json h = {{"outputs",
                   {{{"name", "a"}, {"datatype", "FP32"}, {"shape", {2}}, {"parameters", {{"binary_data_size", 8}}}},
                    {{"name", "b"}, {"datatype", "FP32"}, {"shape", {1}}, {"parameters", {{"binary_data_size", 4}}}}}}};
  const std::string head = h.dump();
  const std::string body = head + float_bytes({0.5F, -1.0F}) + float_bytes({3.0F});
  auto r = kserve::parse_infer_response(body, head.size());
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->size(), 2U);
  EXPECT_EQ((*r)[0].values, (std::vector<float>{0.5F, -1.0F}));
  EXPECT_EQ((*r)[1].values, (std::vector<float>{3.0F}));
}

TEST(KserveResponse, JsonOutputsFlatOrNestedAreAccepted) {
  const json h = {{"outputs",
                   {{{"name", "a"}, {"datatype", "FP32"}, {"shape", {2, 2}}, {"data", {{1, 2}, {3, 4}}}},
                    {{"name", "b"}, {"datatype", "FP32"}, {"shape", {2}}, {"data", {5, 6}}}}}};
  auto r = kserve::parse_infer_response(h.dump(), std::nullopt);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ((*r)[0].values, (std::vector<float>{1, 2, 3, 4}));
  EXPECT_EQ((*r)[1].values, (std::vector<float>{5, 6}));
}

struct BadReply {
  std::string name;
  std::string body;
  std::optional<std::size_t> header_length;
  std::string says;
};

class KserveMalformed : public ::testing::TestWithParam<BadReply> {};

TEST_P(KserveMalformed, IsANamedMalformedBodyFailure) {
  const auto& p = GetParam();
  auto r = kserve::parse_infer_response(p.body, p.header_length);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(kserve::failure_of(r.error()), Failure::kMalformedBody) << r.error().message;
  EXPECT_NE(r.error().message.find("kserve malformed body: "), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find(p.says), std::string::npos) << r.error().message;
}

const std::string kOneOutput =
    R"({"outputs":[{"name":"a","datatype":"FP32","shape":[2],"parameters":{"binary_data_size":8}}]})";

INSTANTIATE_TEST_SUITE_P(
    Replies, KserveMalformed,
    ::testing::Values(
        BadReply{"NotJson", "<html>", std::nullopt, "not a JSON object"},
        BadReply{"NoOutputs", R"({"model_name":"m"})", std::nullopt, "no \"outputs\""},
        BadReply{"HeaderLongerThanBody", "{}", 10, "exceeds the body"},
        BadReply{"BinaryCut", kOneOutput + "abcd", kOneOutput.size(), "ends before"},
        BadReply{"BytesLeftOver", kOneOutput + std::string(12, 'x'), kOneOutput.size(), "bytes after"},
        BadReply{"SizeDisagreesWithShape",
                 R"({"outputs":[{"name":"a","datatype":"FP32","shape":[3],"parameters":{"binary_data_size":8}}]})",
                 std::nullopt, "binary_data_size 8"},
        BadReply{"DataCountDisagreesWithShape",
                 R"({"outputs":[{"name":"a","datatype":"FP32","shape":[3],"data":[1,2]}]})", std::nullopt,
                 "2 values for shape [3]"}),
    [](const auto& info) { return info.param.name; });

kserve::ModelMetadata tiny_metadata(std::int64_t batch = -1) {
  kserve::ModelMetadata m;
  m.name = "gdino";
  m.inputs = {{"img", "FP32", {batch, 3, 48, 80}},         {"img_mask", "BOOL", {batch, 48, 80}},
              {"input_ids", "INT64", {batch, 16}},         {"attention_mask", "BOOL", {batch, 16}},
              {"position_ids", "INT64", {batch, 16}},      {"token_type_ids", "INT64", {batch, 16}},
              {"text_token_mask", "BOOL", {batch, 16, 16}}};
  m.outputs = {{"logits__0", "FP32", {batch, 900, 256}}, {"boxes__1", "FP32", {batch, 900, 4}}};
  return m;
}

TEST(KserveMetadata, CanvasTextLengthAndTritonOutputNamesComeFromTheServer) {
  auto m = check_gdino_metadata(tiny_metadata(), KserveConfig{});
  ASSERT_TRUE(m.ok()) << m.error().message;
  EXPECT_EQ(m->canvas, (ImageSize{80, 48}));
  EXPECT_EQ(m->text_length, 16U);
  EXPECT_EQ(m->batch, -1);
  EXPECT_EQ(m->logits_name, "logits__0");
  EXPECT_EQ(m->boxes_name, "boxes__1");
  EXPECT_EQ(m->input_names[6], "text_token_mask");
}

TEST(KserveMetadata, VariableDimensionsFallBackToTheConfig) {
  auto md = tiny_metadata();
  md.inputs[0].shape = {-1, 3, -1, -1};
  md.inputs[1].shape = {-1, -1, -1};
  for (std::size_t i = 2; i < 7; ++i)
    for (std::size_t d = 1; d < md.inputs[i].shape.size(); ++d) md.inputs[i].shape[d] = -1;
  KserveConfig c;
  c.input_width = 640;
  c.input_height = 480;
  auto m = check_gdino_metadata(md, c);
  ASSERT_TRUE(m.ok()) << m.error().message;
  EXPECT_EQ(m->canvas, (ImageSize{640, 480}));
  EXPECT_EQ(m->text_length, 0U);  // the caption's own length
}

struct BadMetadata {
  std::string name;
  std::function<void(kserve::ModelMetadata&)> edit;
  std::string says;
};

class KserveWrongShape : public ::testing::TestWithParam<BadMetadata> {};

TEST_P(KserveWrongShape, IsANamedWrongShapeFailure) {
  auto md = tiny_metadata();
  GetParam().edit(md);
  auto m = check_gdino_metadata(md, KserveConfig{});
  ASSERT_FALSE(m.ok());
  EXPECT_EQ(kserve::failure_of(m.error()), Failure::kWrongShape) << m.error().message;
  EXPECT_NE(m.error().message.find(GetParam().says), std::string::npos) << m.error().message;
}

INSTANTIATE_TEST_SUITE_P(
    Metadata, KserveWrongShape,
    ::testing::Values(BadMetadata{"MissingInput", [](auto& m) { m.inputs.erase(m.inputs.begin() + 1); },
                                  "no input \"img_mask\""},
                      BadMetadata{"GreyImage", [](auto& m) { m.inputs[0].shape[1] = 1; },
                                  "input \"img\" is FP32 [-1,1,48,80]; expected FP32 [-1,3,-1,-1]"},
                      BadMetadata{"Fp16Image", [](auto& m) { m.inputs[0].datatype = "FP16"; }, "is FP16"},
                      BadMetadata{"MaskOfAnotherCanvas",
                                  [](auto& m) {
                                    m.inputs[1].shape = {-1, 40, 80};
                                  },
                                  "canvas size"},
                      BadMetadata{"TextLengthsDisagree",
                                  [](auto& m) {
                                    m.inputs[4].shape = {-1, 8};
                                  },
                                  "different lengths"},
                      BadMetadata{"BoxesOfThree", [](auto& m) { m.outputs[1].shape[2] = 3; }, "output \"boxes__1\""},
                      BadMetadata{"TooFewTextColumns", [](auto& m) { m.outputs[0].shape[2] = 8; }, "fewer than L=16"}),
    [](const auto& info) { return info.param.name; });

TEST(KserveGdinoRequest, SendsTheSevenTensorsOfTheInProcessBackendPerFrame) {
  const auto tok = testing::small_tokenizer();
  CaptionOptions co;
  co.pad_to = 16;
  auto cap = encode_caption(tok, std::vector<std::string>{"red cube"}, co);
  ASSERT_TRUE(cap.ok());
  auto model = check_gdino_metadata(tiny_metadata(), KserveConfig{});
  ASSERT_TRUE(model.ok());
  GdinoImageInput f;
  f.chw.assign(std::size_t{3} * 48 * 80, 0.25F);
  f.mask.assign(std::size_t{48} * 80, 1);
  const GdinoImageInput* frames[] = {&f, &f};
  auto r = encode_gdino_request(*model, *cap, frames, "id");
  ASSERT_TRUE(r.ok()) << r.error().message;
  const json h = json::parse(r->body.substr(0, r->header_length));
  ASSERT_EQ(h["inputs"].size(), 7U);
  for (std::size_t i = 0; i < 7; ++i) EXPECT_EQ(h["inputs"][i]["name"], kGdinoInputNames[i]);
  EXPECT_EQ(h["inputs"][0]["shape"], json::array({2, 3, 48, 80}));
  EXPECT_EQ(h["inputs"][1]["datatype"], "BOOL");
  EXPECT_EQ(h["inputs"][6]["shape"], json::array({2, 16, 16}));
  const std::size_t bytes =
      std::size_t{2} * (std::size_t{3} * 48 * 80 * 4 + std::size_t{48} * 80 + std::size_t{16} * 8 * 3 + 16 + 256);
  EXPECT_EQ(r->body.size() - r->header_length, bytes);
}

TEST(KserveGdinoRequest, AFixedBatchOfOneRefusesTwoFrames) {
  auto model = check_gdino_metadata(tiny_metadata(1), KserveConfig{});
  ASSERT_TRUE(model.ok());
  const auto tok = testing::small_tokenizer();
  auto cap = encode_caption(tok, std::vector<std::string>{"red cube"}, {});
  GdinoImageInput f;
  const GdinoImageInput* frames[] = {&f, &f};
  auto r = encode_gdino_request(*model, *cap, frames, "id");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(kserve::failure_of(r.error()), Failure::kWrongShape);
}

TEST(KserveGdinoOutputs, ReplyShapesOtherThanTheCaptionNeedsAreAWrongShape) {
  auto model = check_gdino_metadata(tiny_metadata(), KserveConfig{});
  ASSERT_TRUE(model.ok());
  const auto tok = testing::small_tokenizer();
  auto cap = encode_caption(tok, std::vector<std::string>{"red cube"}, {});
  std::vector<kserve::OutputTensor> outs = {
      {"logits__0", {1, 900, 256}, std::vector<float>(std::size_t{900} * 256, -20.0F)},
      {"boxes__1", {1, 900, 3}, std::vector<float>(std::size_t{900} * 3, 0.5F)}};
  const std::vector<std::string> q = {"red cube"};
  auto r = gdino_detections_from_outputs(*model, outs, 1, *cap, q, {});
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(kserve::failure_of(r.error()), Failure::kWrongShape) << r.error().message;
  outs[1] = {"boxes__1", {1, 900, 4}, std::vector<float>(std::size_t{900} * 4, 0.5F)};
  r = gdino_detections_from_outputs(*model, outs, 1, *cap, q, {});
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_TRUE(r->front().empty());  // every logit at -20: nothing above box_threshold
}

TEST(KserveConfigJson, ParsesTheSectionAndNamesBadKeys) {
  auto c = kserve_config_from_json(json{{"url", "http://127.0.0.1:8000"},
                                        {"model", "gdino"},
                                        {"version", "1"},
                                        {"timeout_ms", 250},
                                        {"max_in_flight", 2},
                                        {"vocab", "/v.txt"}});
  ASSERT_TRUE(c.ok()) << c.error().message;
  EXPECT_EQ(c->timeout_ms, 250);
  EXPECT_EQ(c->max_in_flight, 2);
  EXPECT_EQ(kserve_model_path(*c), "/v2/models/gdino/versions/1");
  auto bad = kserve_config_from_json(json{{"url", "grpc://x"}, {"vocab", "/v"}});
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("kserve.url"), std::string::npos) << bad.error().message;
  bad = kserve_config_from_json(json{{"url", "http://x"}, {"vocab", "/v"}, {"max_in_flight", 0}});
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("kserve.max_in_flight"), std::string::npos) << bad.error().message;
  bad = kserve_config_from_json(json{{"url", "http://x"}, {"vocab", "/v"}, {"bogus", 1}});
  ASSERT_FALSE(bad.ok());
}

TEST(KserveConfigJson, RefusesATokenInClearTextToARemoteHost) {
  auto c = kserve_config_from_json(json{{"url", "http://gpu.example.com:8000"}, {"vocab", "/v"}, {"token", "s3"}});
  ASSERT_FALSE(c.ok());
  EXPECT_NE(c.error().message.find("clear text to gpu.example.com"), std::string::npos) << c.error().message;
  EXPECT_TRUE(kserve_config_from_json(json{{"url", "https://gpu.example.com"}, {"vocab", "/v"}, {"token", "s3"}}).ok());
  EXPECT_TRUE(kserve_config_from_json(json{{"url", "http://127.0.0.1:8000"}, {"vocab", "/v"}, {"token", "s3"}}).ok());
  EXPECT_FALSE(kserve_check_token_transport("http://127.0.0.1.evil.com/", true).ok());
  EXPECT_TRUE(kserve_check_token_transport("http://[::1]:8000/", true).ok());
}

}  // namespace
}  // namespace grasp::perception
