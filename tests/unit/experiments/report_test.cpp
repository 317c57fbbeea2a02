#include "grasp/experiments/report.hpp"
#include "grasp/experiments/stats.hpp"

#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

namespace grasp::experiments {
namespace {

EpisodeResult trial(const char* level, const char* target, bool ok, const char* config = "full") {
  EpisodeResult r;
  r.level = level;
  r.target = target;
  r.config = config;
  r.success = ok;
  r.outcome = ok ? "success" : "misaligned (lateral)";
  r.total_s = 100.0;
  r.network_mean_s = 3.5;
  r.inference_p95_s = 3.4;
  return r;
}

TEST(Report, TableOneShowsThePaperFigureBesideOurs) {
  std::vector<EpisodeResult> rs = {trial("easy", "brown block", true), trial("easy", "brown block", false)};
  const std::string md = table1_markdown(rs);
  EXPECT_NE(md.find("| easy | Brown Block | 7/10 | - | 1/2 | misaligned x1 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| easy | 86.67% | - | 50.00% |"), std::string::npos) << md;
}

TEST(Report, TableOneShowsThePaperSystemBesideOurFullSystem) {
  std::vector<EpisodeResult> rs = {trial("easy", "brown block", true), trial("easy", "brown block", true),
                                   trial("easy", "brown block", false, "paper_system"),
                                   trial("easy", "brown block", true, "paper_system")};
  const std::string md = table1_markdown(rs);
  EXPECT_NE(md.find("| easy | Brown Block | 7/10 | 1/2 | 2/2 | - |"), std::string::npos) << md;
  EXPECT_NE(md.find("| easy | 86.67% | 50.00% | 100.00% |"), std::string::npos) << md;
}

TEST(Report, TableOneMarksRowsAnsweredWithOracleBoxesAndSumsWithoutThem) {
  std::vector<EpisodeResult> rs = {trial("easy", "brown block", true), trial("easy", "bubble wrap", false)};
  rs[0].detector = "hybrid";
  rs[1].detector = "hybrid (oracle: bubble wrap)";
  const std::string md = table1_markdown(rs);
  EXPECT_NE(md.find("| easy | Bubble Wrap † | 10/10 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| oracle (ground truth) |"), std::string::npos) << md;
  EXPECT_NE(md.find("| easy | Brown Block | 7/10 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| embedded detector |"), std::string::npos) << md;
  // The level over the paper's three objects (26/30) and both our rows (1/2); over the detector
  // row only: paper 7/10, ours 1/1.
  EXPECT_NE(md.find("| easy | 86.67% | - | 50.00% |"), std::string::npos) << md;
  EXPECT_NE(md.find("| easy | 70.00% | - | 100.00% |"), std::string::npos) << md;
}

TEST(Report, TableTwoRowsCarryThePaperLatencies) {
  std::vector<EpisodeResult> rs = {trial("medium", "yellow tape", true, "open_loop")};
  const std::string md = table2_markdown(rs);
  EXPECT_NE(md.find("| Open | yes | yes | Logit | 4/10 / 1/1 | 4.42 / 3.50 | 5.50 / 3.40 | 12.42 / 100.00 |"),
            std::string::npos)
      << md;
}

TEST(Report, TableTwoCountsTheTrialsAnsweredWithOracleBoxes) {
  std::vector<EpisodeResult> rs = {trial("medium", "yellow tape", true, "first_selection"),
                                   trial("medium", "letter T", false, "first_selection")};
  rs[1].detector = "hybrid (oracle: letter T)";
  const std::string md = table2_markdown(rs);
  EXPECT_NE(md.find("| 1/2 |\n"), std::string::npos) << md;
}

TEST(Report, CsvHasAHeaderAndOneRowPerEpisode) {
  const auto dir = std::filesystem::temp_directory_path() / "grasp_report_test";
  std::filesystem::create_directories(dir);
  const auto path = dir / "r.csv";
  std::filesystem::remove(path);
  ASSERT_TRUE(
      write_csv(path, "table1", {trial("easy", "pink bottle", true), trial("hard", "magenta marker", false)}).ok());
  std::ifstream f(path);
  std::string line;
  int lines = 0;
  while (std::getline(f, line)) ++lines;
  EXPECT_EQ(lines, 3);
  ASSERT_TRUE(write_chart_png(dir / "c.png", {trial("easy", "pink bottle", true)}, {}, {}).ok());
  EXPECT_GT(std::filesystem::file_size(dir / "c.png"), 1000u);
}

TEST(Report, ProgressBarFillsInProportion) {
  const std::string b = progress_bar(5, 10, "x", 10);
  EXPECT_EQ(b.substr(0, 13), "[#####.....] ");
}

}  // namespace
}  // namespace grasp::experiments

namespace grasp::experiments {
namespace {

TEST(WilsonInterval, MatchesTheTextbookValuesAndStaysInsideZeroToOne) {
  const Interval nine = wilson_interval(9, 10);
  EXPECT_NEAR(nine.lo, 0.5958, 1e-3);
  EXPECT_NEAR(nine.hi, 0.9821, 1e-3);
  const Interval none = wilson_interval(0, 10);
  EXPECT_DOUBLE_EQ(none.lo, 0.0);
  EXPECT_NEAR(none.hi, 0.2775, 1e-3);
  const Interval all = wilson_interval(30, 30);
  EXPECT_NEAR(all.lo, 0.8865, 1e-3);
  EXPECT_DOUBLE_EQ(all.hi, 1.0);
}

}  // namespace
}  // namespace grasp::experiments
