// The GroundingDINO config section (torch-free, so tested without libtorch).
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "grasp/perception/gdino.hpp"

namespace grasp::perception {
namespace {

std::string error_of(const char* text) {
  auto r = gdino_config_from_json(nlohmann::json::parse(text));
  return r.ok() ? std::string("(accepted)") : r.error().message;
}

TEST(GdinoConfig, ParsesAndValidatesKeys) {
  auto c = gdino_config_from_json(nlohmann::json::parse(
      R"({"model":"m.pt","vocab":"v.txt","device":"cuda","box_threshold":0.4,"text_length":64,"max_batch":4})"));
  ASSERT_TRUE(c.ok()) << c.error().message;
  EXPECT_EQ(c->device, "cuda");
  EXPECT_DOUBLE_EQ(c->post.box_threshold, 0.4);
  EXPECT_EQ(c->text_length, 64U);
  EXPECT_EQ(c->max_batch, 4U);
  EXPECT_EQ(c->model, "m.pt");
  EXPECT_EQ(c->vocab, "v.txt");
}

TEST(GdinoConfig, DefaultsAreUpstreamsResizeOnALandscapeCanvas) {
  auto c = gdino_config_from_json(nlohmann::json::parse(R"({"model":"m.pt","vocab":"v.txt"})"));
  ASSERT_TRUE(c.ok()) << c.error().message;
  EXPECT_EQ(c->resize_short_side, 800);
  EXPECT_EQ(c->resize_max_side, 1333);
  EXPECT_EQ(c->input_width, 1333);
  EXPECT_EQ(c->input_height, 800);
  auto d = gdino_config_from_json(nlohmann::json::parse(
      R"({"model":"m.pt","vocab":"v.txt","input_width":1066,"resize_short_side":600,"resize_max_side":1000})"));
  ASSERT_TRUE(d.ok()) << d.error().message;
  EXPECT_EQ(d->input_width, 1066);
  EXPECT_EQ(d->resize_short_side, 600);
  EXPECT_EQ(d->resize_max_side, 1000);
}

TEST(GdinoConfig, RejectionsNameTheKey) {
  EXPECT_EQ(error_of(R"({"model":"m.pt","vocab":"v.txt","box_threshold":2})"),
            "gdino.box_threshold: must be in [0, 1], got 2");
  EXPECT_EQ(error_of(R"({"model":"m.pt","vocab":"v.txt","devcie":"cpu"})"),
            "gdino.devcie: unknown key (allowed: model, vocab, device, input_width, input_height, "
            "resize_short_side, resize_max_side, text_length, box_threshold, text_threshold, nms_iou, "
            "max_detections, dry_run_on_load, max_batch)");
  EXPECT_EQ(error_of(R"({"vocab":"v.txt"})"), "gdino.model: required");
  EXPECT_EQ(error_of(R"({"model":"","vocab":"v.txt"})"), "gdino.model: must not be empty");
  EXPECT_EQ(error_of(R"({"model":"m.pt","vocab":"v.txt","device":"tpu"})"),
            "gdino.device: must be \"cpu\" or \"cuda[:N]\", got \"tpu\"");
  EXPECT_EQ(error_of(R"({"model":"m.pt","vocab":"v.txt","text_length":257})"),
            "gdino.text_length: must be in [0, 256], got 257");
  EXPECT_EQ(error_of(R"({"model":"m.pt","vocab":"v.txt","dry_run_on_load":"yes"})"),
            "gdino.dry_run_on_load: must be true or false, got \"yes\"");
  EXPECT_EQ(error_of(R"({"model":"m.pt","vocab":"v.txt","max_batch":0})"),
            "gdino.max_batch: must be in [1, 64], got 0");
  EXPECT_EQ(error_of("[]"), "gdino: must be an object, got []");
}

}  // namespace
}  // namespace grasp::perception
