// The C++ GroundingDINO text masks and image resize against upstream's own code: the C++ side
// writes what it built to a JSON file, and upstream_gdino_check.py recomputes it with verbatim
// copies of upstream's generate_masks_with_special_tokens_and_transfer_map and
// get_size_with_aspect_ratio (python3-torch), reporting every difference. Built only where
// GRASP_SYSTEM_PYTHON can import torch.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "grasp/perception/gdino_image.hpp"
#include "grasp/perception/gdino_text.hpp"
#include "test_vocab.hpp"

namespace grasp::perception {
namespace {

nlohmann::json caption_case(const WordPieceTokenizer& tok, const std::vector<std::string>& queries, std::size_t pad) {
  CaptionOptions opt;
  opt.pad_to = pad;
  const auto c = encode_caption(tok, queries, opt).value();
  nlohmann::json mask = nlohmann::json::array();
  for (std::size_t r = 0; r < c.length; ++r) {
    nlohmann::json row = nlohmann::json::array();
    for (std::size_t t = 0; t < c.length; ++t) row.push_back(c.text_token_mask[r * c.length + t] != 0);
    mask.push_back(std::move(row));
  }
  return {{"caption", make_caption(queries) + (pad > 0 ? " (padded to " + std::to_string(pad) + ")" : "")},
          {"input_ids", c.input_ids},
          {"text_token_mask", mask},
          {"position_ids", c.position_ids}};
}

// Runs the checker; its exit status and what it printed.
std::pair<int, std::string> run_checker(const std::filesystem::path& cases) {
  const std::string cmd =
      std::string(GRASP_SYSTEM_PYTHON) + " " + GRASP_UPSTREAM_CHECK + " " + cases.string() + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  if (p == nullptr) return {-1, "popen failed"};
  std::string out;
  std::array<char, 512> buf{};
  while (std::fgets(buf.data(), static_cast<int>(buf.size()), p) != nullptr) out += buf.data();
  const int status = pclose(p);
  return {status, out};
}

TEST(GdinoUpstream, TextMasksPositionIdsAndResizeMatchUpstreamsOwnCode) {
  const auto tok = testing::small_tokenizer();
  nlohmann::json cases;
  cases["special"] = {tok.cls_id(), tok.sep_id(), tok.period_id(), tok.question_id()};
  const std::vector<std::vector<std::string>> captions = {
      {"red"},
      {"pink bottle"},
      {"pink bottle", "blue objects", "metal things"},
      {"unaffable creme brulee", "red cube", "yellow taping"},  // word pieces inside phrases
      {"abc", "a", "yellow tape", "blue ball", "red"},
  };
  for (const auto& q : captions) {
    cases["captions"].push_back(caption_case(tok, q, 0));
    cases["captions"].push_back(caption_case(tok, q, 24));  // the export's fixed text length, padded
  }
  const std::vector<std::array<int, 4>> sizes = {
      {640, 480, 800, 1333},   {1920, 1080, 800, 1333}, {1280, 720, 800, 1333},  {480, 640, 800, 1333},
      {1066, 800, 800, 1333},  {1333, 750, 800, 1333},  {4000, 1000, 800, 1333}, {2666, 1001, 800, 1333},
      {2666, 1003, 800, 1333}, {100, 50, 800, 1333},    {3280, 2464, 800, 1333}, {64, 48, 48, 80},
      {96, 48, 48, 80},        {48, 64, 48, 80},        {1, 1000, 800, 1333},    {999, 1000, 800, 1333},
  };
  for (const auto& s : sizes) {
    const ImageSize r = gdino_resize_size({s[0], s[1]}, s[2], s[3]);
    cases["sizes"].push_back(
        {{"w", s[0]}, {"h", s[1]}, {"short", s[2]}, {"max", s[3]}, {"out_w", r.width}, {"out_h", r.height}});
  }
  const auto path = std::filesystem::temp_directory_path() / "grasp_gdino_upstream_cases.json";
  std::ofstream(path) << cases.dump();
  const auto [status, out] = run_checker(path);
  std::filesystem::remove(path);
  EXPECT_EQ(status, 0) << out;
  EXPECT_NE(out.find("10 captions, 16 sizes compared, 0 differences"), std::string::npos) << out;
}

}  // namespace
}  // namespace grasp::perception
