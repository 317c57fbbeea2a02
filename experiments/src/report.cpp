#include "grasp/experiments/report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>

#include <opencv2/imgproc.hpp>

#include "grasp/experiments/stats.hpp"
#include "grasp/experiments/suites.hpp"
#include "grasp/render/render.hpp"

namespace grasp::experiments {
namespace {

std::string csv_escape(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

std::string fmt(double v, int prec = 2) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", prec, v);
  return buf;
}

// Outcomes of failed trials, most frequent first: "misaligned x2, no detection x1".
std::string failure_summary(const std::vector<const EpisodeResult*>& rs) {
  std::map<std::string, int> counts;
  for (const auto* r : rs) {
    if (!r->success) {
      std::string o = r->outcome;
      const auto p = o.find(" (");
      if (p != std::string::npos) o = o.substr(0, p);
      ++counts[o];
    }
  }
  std::vector<std::pair<std::string, int>> v(counts.begin(), counts.end());
  std::sort(v.begin(), v.end(), [](const auto& a, const auto& b) { return a.second > b.second; });
  std::string out;
  for (const auto& [k, n] : v) out += (out.empty() ? "" : ", ") + k + " x" + std::to_string(n);
  return out.empty() ? "-" : out;
}

int successes(const std::vector<const EpisodeResult*>& rs) {
  return static_cast<int>(std::count_if(rs.begin(), rs.end(), [](const auto* r) { return r->success; }));
}

std::vector<double> field(const std::vector<const EpisodeResult*>& rs, double EpisodeResult::*f) {
  std::vector<double> v;
  v.reserve(rs.size());
  for (const auto* r : rs) v.push_back(r->*f);
  return v;
}

std::vector<const EpisodeResult*> select(const std::vector<EpisodeResult>& results, const std::string& level,
                                         const std::string& target, const std::string& config) {
  std::vector<const EpisodeResult*> out;
  for (const auto& r : results) {
    if ((level.empty() || r.level == level) && (target.empty() || r.target == target) &&
        (config.empty() || r.config == config)) {
      out.push_back(&r);
    }
  }
  return out;
}

// Whether these episodes' query went to the oracle (hybrid mode names it: "hybrid (oracle: letter T)";
// oracle mode answers every query with ground truth).
bool uses_oracle_boxes(const std::vector<const EpisodeResult*>& rs) {
  return std::any_of(rs.begin(), rs.end(),
                     [](const EpisodeResult* r) { return r->detector.find("oracle") != std::string::npos; });
}

int oracle_trials(const std::vector<const EpisodeResult*>& rs) {
  return static_cast<int>(std::count_if(
      rs.begin(), rs.end(), [](const EpisodeResult* r) { return r->detector.find("oracle") != std::string::npos; }));
}

}  // namespace

Status write_csv(const std::filesystem::path& path, const std::string& suite,
                 const std::vector<EpisodeResult>& results) {
  const bool exists = std::filesystem::exists(path);
  std::ofstream f(path, std::ios::app);
  if (!f) return make_error(ErrorCode::kIo, "cannot write " + path.string());
  if (!exists) {
    f << "suite,level,target,query,config,detector,seed,success,outcome,detected,aligned,grasped,lifted,final_state,"
         "total_s,first_detection_s,aligned_s,network_mean_s,inference_p95_s,inference_mean_s,host_ms_mean,"
         "host_ms_p95,frames,shelf_frames,objects_of_interest,placed_correctly,misplaced,similarity_final,"
         "placement_check,trajectory_hash,wall_s\n";
  }
  for (const auto& r : results) {
    f << suite << ',' << r.level << ',' << csv_escape(r.target) << ',' << csv_escape(r.query) << ',' << r.config << ','
      << csv_escape(r.detector) << ',' << r.seed << ',' << (r.success ? 1 : 0) << ',' << csv_escape(r.outcome) << ','
      << r.detected << ',' << r.aligned << ',' << r.grasped << ',' << r.lifted << ',' << r.final_state << ','
      << fmt(r.total_s, 3) << ',' << fmt(r.first_detection_s, 3) << ',' << fmt(r.aligned_s, 3) << ','
      << fmt(r.network_mean_s, 3) << ',' << fmt(r.inference_p95_s, 3) << ',' << fmt(r.inference_mean_s, 3) << ','
      << fmt(r.host_ms_mean, 3) << ',' << fmt(r.host_ms_p95, 3) << ',' << r.frames << ',' << r.shelf_frames << ','
      << r.objects_of_interest << ',' << r.placed_correctly << ',' << r.misplaced << ',' << fmt(r.similarity_final, 3)
      << ',' << r.placement_check << ',' << r.trajectory_hash << ',' << fmt(r.wall_s, 3) << '\n';
  }
  if (!f) return make_error(ErrorCode::kIo, "write failed: " + path.string());
  return {};
}

std::string table1_markdown(const std::vector<EpisodeResult>& results) {
  std::ostringstream o;
  const bool have_paper_system = !select(results, "", "", "paper_system").empty();
  o << "| Difficulty | Object | Paper | Ours, paper's system | Ours, full system | Our failures (full) | "
       "Mean total s (full) | Boxes |\n";
  o << "|---|---|---|---|---|---|---|---|\n";
  struct Tally {
    int paper = 0, paper_n = 0, sys = 0, sys_n = 0, full = 0, full_n = 0;
  };
  std::map<std::string, Tally> level, real_boxes;  // real_boxes: the rows without oracle boxes
  bool any_oracle = false;
  // The paper's level figure is over its three objects, whichever of ours ran.
  for (const auto& row : paper_table1()) {
    level[row.level].paper += row.successes;
    level[row.level].paper_n += 10;
  }
  for (const auto& row : paper_table1()) {
    const auto full = select(results, row.level, row.object, "full");
    if (full.empty()) continue;
    const auto sys = select(results, row.level, row.object, "paper_system");
    const bool oracle = uses_oracle_boxes(full);
    any_oracle = any_oracle || oracle;
    for (Tally* t : {&level[row.level], oracle ? nullptr : &real_boxes[row.level]}) {
      if (t == nullptr) continue;
      if (t != &level[row.level]) {
        t->paper += row.successes;
        t->paper_n += 10;
      }
      t->sys += successes(sys);
      t->sys_n += static_cast<int>(sys.size());
      t->full += successes(full);
      t->full_n += static_cast<int>(full.size());
    }
    o << "| " << row.level << " | " << row.paper_name << (oracle ? " †" : "") << " | " << row.successes << "/10 | "
      << (sys.empty() ? std::string("-") : std::to_string(successes(sys)) + "/" + std::to_string(sys.size())) << " | "
      << successes(full) << "/" << full.size() << " | " << failure_summary(full) << " | "
      << fmt(mean(field(full, &EpisodeResult::total_s)), 1) << " | "
      << (oracle ? "oracle (ground truth)" : "embedded detector") << " |\n";
  }
  if (any_oracle) {
    o << "\n† Oracle boxes: the embedded detector cannot ground this query, so the simulator's ground-truth boxes "
         "(logit 0.40 + 0.45 x visible fraction, look-alikes 0.2 lower) stand in for GroundingDINO.\n";
  }
  auto pct = [](int s, int n) { return n > 0 ? fmt(100.0 * s / n, 2) + "%" : std::string("-"); };
  auto wilson = [](int s, int n) {
    if (n <= 0) return std::string("-");
    const Interval w = wilson_interval(s, n);
    return fmt(100.0 * w.lo, 1) + "–" + fmt(100.0 * w.hi, 1) + "%";
  };
  auto summary = [&](const std::map<std::string, Tally>& by_level, const char* overall) {
    o << "\n| Difficulty | Paper | Ours, paper's system | Ours, full system | 95 % Wilson, paper's system | "
         "95 % Wilson, full system |\n|---|---|---|---|---|---|\n";
    Tally all;
    for (const char* lvl : {"easy", "medium", "hard"}) {
      const auto it = by_level.find(lvl);
      if (it == by_level.end() || it->second.full_n == 0) continue;
      const Tally& t = it->second;
      all.paper += t.paper, all.paper_n += t.paper_n, all.sys += t.sys, all.sys_n += t.sys_n;
      all.full += t.full, all.full_n += t.full_n;
      o << "| " << lvl << " | " << pct(t.paper, t.paper_n) << " | " << (have_paper_system ? pct(t.sys, t.sys_n) : "-")
        << " | " << pct(t.full, t.full_n) << " | " << (have_paper_system ? wilson(t.sys, t.sys_n) : "-") << " | "
        << wilson(t.full, t.full_n) << " |\n";
    }
    if (all.full_n > 0)
      o << "| " << overall << " | " << pct(all.paper, all.paper_n) << " | "
        << (have_paper_system ? pct(all.sys, all.sys_n) : "-") << " | " << pct(all.full, all.full_n) << " | "
        << (have_paper_system ? wilson(all.sys, all.sys_n) : "-") << " | " << wilson(all.full, all.full_n) << " |\n";
  };
  summary(level, "overall");
  if (any_oracle) {
    o << "\nWithout the oracle rows (only the objects the embedded detector really grounds; the paper's figures "
         "over the same objects):\n";
    summary(real_boxes, "overall, detector rows only");
  }
  return o.str();
}

std::string table2_markdown(const std::vector<EpisodeResult>& results) {
  std::ostringstream o;
  o << "| Loop | Smoothing | Deadband | Selection | Success (paper / ours) | Network s (paper / ours) | "
       "Inference p95 s (paper / ours) | Total s (paper / ours) | Our failures | Host detector ms (mean / p95) | "
       "Oracle-box trials |\n";
  o << "|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& row : paper_table2()) {
    const auto rs = select(results, "", "", row.config);
    if (rs.empty()) continue;
    std::vector<double> host_p95 = field(rs, &EpisodeResult::host_ms_p95);
    o << "| " << row.loop << " | " << row.smoothing << " | " << row.deadband << " | " << row.selection << " | "
      << row.successes << "/10 / " << successes(rs) << "/" << rs.size() << " | " << fmt(row.network_s) << " / "
      << fmt(mean(field(rs, &EpisodeResult::network_mean_s))) << " | " << fmt(row.inference_s) << " / "
      << fmt(mean(field(rs, &EpisodeResult::inference_p95_s))) << " | " << fmt(row.total_s) << " / "
      << fmt(mean(field(rs, &EpisodeResult::total_s))) << " | " << failure_summary(rs) << " | "
      << fmt(mean(field(rs, &EpisodeResult::host_ms_mean)), 1) << " / " << fmt(percentile(host_p95, 0.5), 1) << " | "
      << oracle_trials(rs) << "/" << rs.size() << " |\n";
  }
  return o.str();
}

std::string sorting_markdown(const std::vector<EpisodeResult>& results) {
  std::ostringstream o;
  o << "| Instruction | Trials | Task success | Objects placed correctly | Misplaced | Mean S (final) | "
       "Placement check passed | Mean time (s) |\n";
  o << "|---|---|---|---|---|---|---|---|\n";
  for (const auto& instr : sorting_instructions()) {
    std::vector<const EpisodeResult*> rs;
    for (const auto& r : results) {
      if (r.query == instr) rs.push_back(&r);
    }
    if (rs.empty()) continue;
    std::size_t placed = 0, total = 0, misplaced = 0, check = 0;
    for (const auto* r : rs) {
      placed += r->placed_correctly;
      total += r->objects_of_interest;
      misplaced += r->misplaced;
      check += r->placement_check ? 1 : 0;
    }
    o << "| " << instr << " | " << rs.size() << " | " << successes(rs) << "/" << rs.size() << " | " << placed << "/"
      << total << " | " << misplaced << " | " << fmt(mean(field(rs, &EpisodeResult::similarity_final))) << " | "
      << check << "/" << rs.size() << " | " << fmt(mean(field(rs, &EpisodeResult::total_s)), 1) << " |\n";
  }
  return o.str();
}

struct ChartBar {
  std::string label;
  double paper;  // fraction, < 0 = no paper figure
  double ours;
};
using ChartPanels = std::vector<std::pair<std::string, std::vector<ChartBar>>>;

// One panel per non-empty result set: paper vs. simulated success (or objects placed, sorting).
ChartPanels chart_panels(const std::vector<EpisodeResult>& table1, const std::vector<EpisodeResult>& table2,
                         const std::vector<EpisodeResult>& sorting) {
  using Bar = ChartBar;
  std::vector<std::pair<std::string, std::vector<Bar>>> panels;
  if (!table1.empty()) {
    std::vector<Bar> bars;
    for (const auto& row : paper_table1()) {
      const auto rs = select(table1, row.level, row.object, "full");
      if (rs.empty()) continue;
      bars.push_back({row.paper_name, row.successes / 10.0, static_cast<double>(successes(rs)) / rs.size()});
    }
    panels.emplace_back("Table I: grasp-and-lift success", bars);
  }
  if (!table2.empty()) {
    std::vector<Bar> bars;
    for (const auto& row : paper_table2()) {
      const auto rs = select(table2, "", "", row.config);
      if (rs.empty()) continue;
      bars.push_back({row.config, row.successes / 10.0, static_cast<double>(successes(rs)) / rs.size()});
    }
    panels.emplace_back("Table II: ablations, success", bars);
  }
  if (!sorting.empty()) {
    std::vector<Bar> bars;
    int k = 0;
    for (const auto& instr : sorting_instructions()) {
      ++k;
      std::size_t placed = 0, total = 0;
      for (const auto& r : sorting) {
        if (r.query == instr) {
          placed += r.placed_correctly;
          total += r.objects_of_interest;
        }
      }
      if (total == 0) continue;
      bars.push_back({"instr " + std::to_string(k), -1.0, static_cast<double>(placed) / total});
    }
    panels.emplace_back("Sorting: objects placed correctly (no paper figure)", bars);
  }
  return panels;
}

constexpr int kChartPanelH = 300, kChartWidth = 1100, kChartMargin = 60;

// Draws panel p (title, axis, 25 % grid lines and its paper/ours bar pairs).
void draw_chart_panel(cv::Mat& img, std::size_t p, const std::string& title, const std::vector<ChartBar>& bars) {
  const int panel_h = kChartPanelH, width = kChartWidth, margin = kChartMargin;
  const cv::Scalar paper_c(170, 120, 60), ours_c(40, 140, 230), ink(40, 40, 40);
  const int top = 40 + static_cast<int>(p) * panel_h;
  const int base = top + panel_h - 70;
  const int plot_h = panel_h - 110;
  cv::putText(img, title, {margin, top + 20}, cv::FONT_HERSHEY_SIMPLEX, 0.6, ink, 1, cv::LINE_AA);
  cv::line(img, {margin, base}, {width - 20, base}, ink, 1);
  for (int t = 0; t <= 4; ++t) {
    const int y = base - plot_h * t / 4;
    cv::line(img, {margin - 4, y}, {width - 20, y}, cv::Scalar(225, 225, 225), 1);
    cv::putText(img, std::to_string(25 * t) + "%", {8, y + 4}, cv::FONT_HERSHEY_SIMPLEX, 0.4, ink, 1, cv::LINE_AA);
  }
  if (bars.empty()) return;
  const int slot = (width - margin - 30) / static_cast<int>(bars.size());
  for (std::size_t b = 0; b < bars.size(); ++b) {
    const int x0 = margin + static_cast<int>(b) * slot + slot / 8;
    const int bw = slot * 3 / 8;
    if (bars[b].paper >= 0.0) {
      cv::rectangle(img, {x0, base - static_cast<int>(plot_h * bars[b].paper)}, {x0 + bw - 2, base}, paper_c,
                    cv::FILLED);
    }
    cv::rectangle(img, {x0 + bw, base - static_cast<int>(plot_h * bars[b].ours)}, {x0 + 2 * bw - 2, base}, ours_c,
                  cv::FILLED);
    std::string label = bars[b].label;
    if (label.size() > 18) label = label.substr(0, 17) + ".";
    cv::putText(img, label, {x0 - slot / 10, base + 18 + 14 * static_cast<int>(b % 2)}, cv::FONT_HERSHEY_SIMPLEX, 0.38,
                ink, 1, cv::LINE_AA);
  }
}

Status write_chart_png(const std::filesystem::path& path, const std::vector<EpisodeResult>& table1,
                       const std::vector<EpisodeResult>& table2, const std::vector<EpisodeResult>& sorting) {
  const ChartPanels panels = chart_panels(table1, table2, sorting);
  if (panels.empty()) return make_error(ErrorCode::kInvalidArgument, "chart: no results");
  const int panel_h = kChartPanelH, width = kChartWidth;
  cv::Mat img(panel_h * static_cast<int>(panels.size()) + 40, width, CV_8UC3, cv::Scalar(255, 255, 255));
  const cv::Scalar paper_c(170, 120, 60), ours_c(40, 140, 230);
  cv::putText(img, "paper", {width - 250, 25}, cv::FONT_HERSHEY_SIMPLEX, 0.55, paper_c, 2);
  cv::putText(img, "ours (simulated)", {width - 170, 25}, cv::FONT_HERSHEY_SIMPLEX, 0.55, ours_c, 2);
  for (std::size_t p = 0; p < panels.size(); ++p) draw_chart_panel(img, p, panels[p].first, panels[p].second);
  return render::write_png(img, path.string());
}

std::string progress_bar(std::size_t done, std::size_t total, const std::string& note, int width) {
  // Built by appending, not as "[" + std::string(...): GCC 12 inlines that operator+ into an
  // insert at 0 and reports a false -Wrestrict (GCC bug 105329). Clamped: done > total (a resumed
  // run) must not make the '.' count negative, which would throw std::length_error.
  const double f = total == 0 ? 1.0 : std::clamp(static_cast<double>(done) / static_cast<double>(total), 0.0, 1.0);
  const std::size_t w = width > 0 ? static_cast<std::size_t>(width) : 0;
  const std::size_t filled = std::min(w, static_cast<std::size_t>(std::lround(f * static_cast<double>(w))));
  std::string bar;
  bar.reserve(w + 3);
  bar += '[';
  bar.append(filled, '#');
  bar.append(w - filled, '.');
  bar += "] ";
  char counts[32];
  std::snprintf(counts, sizeof counts, "%4zu/%-4zu ", done, total);
  std::string n = note.size() > 60 ? note.substr(0, 59) + "." : note;
  return bar + counts + n;
}

}  // namespace grasp::experiments
