#include "grasp/host_report/task_recorder.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>

#include "grasp/image/jpeg.hpp"
#include "grasp/render/render.hpp"
#include "grasp/render/report.hpp"

namespace grasp::host_report {
namespace {

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  // Nearest rank, ties up (the index is never negative, so floor(x + 0.5) rounds it).
  const auto k = static_cast<std::size_t>(std::floor(p * static_cast<double>(v.size() - 1) + 0.5));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

void push_bounded(std::vector<double>& v, double x) {
  if (v.size() < kMaxTimingSamples) v.push_back(x);
}

Result<cv::Mat> decode_bgr(const std::vector<std::uint8_t>& jpeg) {
  auto dec = image::JpegDecoder::create({});
  if (!dec) return dec.error();
  image::RgbImage img;
  if (auto s = dec->decode(jpeg, img); !s) return s.error();
  return render::bgr_from_rgb(img);
}

}  // namespace

TaskRecorder::TaskRecorder(std::uint32_t task_id, GoalState goal, std::function<std::int64_t()> now_us,
                           perception::SimilarityConfig similarity)
    : task_id_(task_id),
      goal_(std::move(goal)),
      goal_boxes_(perception::goal_boxes(goal_)),
      now_us_(std::move(now_us)),
      similarity_(similarity) {}

void TaskRecorder::on_frame(const host_link::FrameRecord& r) noexcept {
  if (r.task_id != task_id_) return;
  try {
    std::lock_guard<std::mutex> lock(mu_);
    const std::int64_t now = now_us_();
    if (start_us_ < 0) start_us_ = now;
    robot_ = r.robot;
    push_bounded(decode_ms_, static_cast<double>(r.reply.timings.decode_us) / 1000.0);
    push_bounded(inference_ms_, static_cast<double>(r.reply.timings.inference_us) / 1000.0);
    // Frame times on the robot's clock: in the simulator the host's wall clock runs 10x faster
    // than the task (a 270 s task in 27 s), and over a real link it adds the link's delays.
    const auto capture_us = static_cast<std::int64_t>(r.frame.capture_time_us);
    if (first_capture_us_ < 0) first_capture_us_ = capture_us;
    const double t_s = static_cast<double>(capture_us - first_capture_us_) * 1e-6;
    auto keep = [&](std::string label) {
      KeptFrame k;
      k.label = std::move(label);
      k.t_s = t_s;
      k.state = state_;
      k.jpeg.assign(r.frame.jpeg.begin(), r.frame.jpeg.end());
      k.detections = r.reply.detections;
      k.has_target = has_target_;
      k.target = target_box_;
      return k;
    };
    if (r.frame.camera == CameraId::kShelf) {
      ++shelf_frames_;
      last_similarity_ = r.reply.goal_similarity;
      max_similarity_ = std::max(max_similarity_, last_similarity_);
      last_shelf_ = keep("shelf");
      return;
    }
    ++effector_frames_;
    // Key moments: the first frame with a detection, and the first frame in each new FSM state.
    if (key_frames_.size() >= kMaxKeyFrames) return;
    if (!first_detection_kept_ && !r.reply.detections.empty()) {
      first_detection_kept_ = true;
      kept_state_ = state_;
      key_frames_.push_back(keep("first detection"));
    } else if (!state_.empty() && state_ != kept_state_ && state_ != "IDLE") {
      kept_state_ = state_;
      key_frames_.push_back(keep(state_));
    }
  } catch (...) {
    // Out of memory while copying a frame: the report loses that frame, the robot loses nothing.
  }
}

void TaskRecorder::on_telemetry(const std::string& robot, const proto::TelemetryMsg& t) noexcept {
  try {
    std::lock_guard<std::mutex> lock(mu_);
    const std::int64_t now = now_us_();
    if (start_us_ < 0) start_us_ = now;
    robot_ = robot;
    placed_ = t.placed;
    has_target_ = t.has_target;
    target_group_ = t.target_group;
    target_box_ = t.target_box;
    if (t.fsm_state != state_) {
      if (timeline_.size() < kMaxTimeline) {
        timeline_.push_back({{"t_s", static_cast<double>(now - start_us_) * 1e-6},
                             {"from", state_.empty() ? "?" : state_},
                             {"to", t.fsm_state},
                             {"placed", t.placed}});
      }
      state_ = t.fsm_state;
      if (state_ != "IDLE" && state_ != "DONE") worked_ = true;
      if (state_ == "DONE" && worked_) done_ = true;
    }
  } catch (...) {
  }
}

bool TaskRecorder::done() const {
  std::lock_guard<std::mutex> lock(mu_);
  return done_;
}

std::string TaskRecorder::progress() const {
  std::lock_guard<std::mutex> lock(mu_);
  std::string target = "none";
  if (has_target_ && target_group_ < goal_.groups.size()) target = "'" + goal_.groups[target_group_].query + "'";
  char buf[320];
  std::snprintf(buf, sizeof buf, "robot %s: %s, target %s, S %s, placed %u, frames %llu effector / %llu shelf",
                robot_.empty() ? "?" : robot_.c_str(), state_.empty() ? "?" : state_.c_str(), target.c_str(),
                last_similarity_ < 0 ? "-" : std::to_string(last_similarity_).substr(0, 4).c_str(), placed_,
                static_cast<unsigned long long>(effector_frames_), static_cast<unsigned long long>(shelf_frames_));
  return buf;
}

nlohmann::json TaskRecorder::metrics() const {
  std::lock_guard<std::mutex> lock(mu_);
  nlohmann::json j;
  j["robot"] = robot_;
  j["task_id"] = task_id_;
  j["instruction"] = goal_.instruction;
  j["final_state"] = state_;
  j["done"] = done_;
  j["placed_by_fsm"] = placed_;
  j["effector_frames"] = effector_frames_;
  j["shelf_frames"] = shelf_frames_;
  j["key_frames"] = key_frames_.size();
  nlohmann::json key_t = nlohmann::json::array();  // the contact sheet's times: the robot's task time
  for (const auto& k : key_frames_) key_t.push_back(k.t_s);
  j["key_frames_t_s"] = std::move(key_t);
  j["similarity_final"] = last_similarity_;
  j["similarity_max"] = max_similarity_;
  const auto pr = perception::check_placement(goal_, last_shelf_.detections);
  j["placement_check"] = shelf_frames_ > 0 && pr.all_placed && pr.groups_without_detections.empty();
  j["placement_checked_detections"] = pr.checked;
  j["placement_violations"] = pr.violations.size();
  j["groups_without_detections"] = pr.groups_without_detections;
  j["host_decode_ms"] = {{"p50", percentile(decode_ms_, 0.5)}, {"p95", percentile(decode_ms_, 0.95)}};
  j["host_inference_ms"] = {{"p50", percentile(inference_ms_, 0.5)}, {"p95", percentile(inference_ms_, 0.95)}};
  j["wall_s"] = start_us_ < 0 ? 0.0 : static_cast<double>(now_us_() - start_us_) * 1e-6;
  j["timeline"] = timeline_;
  j["goal"] = to_json(goal_);
  nlohmann::json dets = nlohmann::json::array();
  for (const auto& d : last_shelf_.detections) {
    dets.push_back({{"label", d.label}, {"box", {d.box.cx, d.box.cy, d.box.w, d.box.h}}, {"logit", d.logit}});
  }
  j["final_shelf_detections"] = dets;
  return j;
}

Status TaskRecorder::write(const std::filesystem::path& dir) const {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return make_error(ErrorCode::kIo, "cannot create " + dir.string() + ": " + ec.message());
  const nlohmann::json m = metrics();
  std::vector<KeptFrame> frames;
  KeptFrame shelf;
  {
    std::lock_guard<std::mutex> lock(mu_);
    frames = key_frames_;
    shelf = last_shelf_;
  }
  auto goal_pic = render::render_goal(goal_);
  if (!goal_pic) return goal_pic.error();
  if (auto s = render::write_png(*goal_pic, (dir / "goal.png").string()); !s) return s;

  std::vector<cv::Mat> tiles;
  for (const auto& k : frames) {
    auto bgr = decode_bgr(k.jpeg);
    if (!bgr) continue;  // a frame the host could not decode was never answered, so never kept
    tiles.push_back(render::annotate_frame(
        *bgr, {k.detections, &goal_, k.has_target, k.target, render::key_frame_caption(k.t_s, k.state, k.label)}));
  }
  if (!shelf.jpeg.empty()) {
    auto bgr = decode_bgr(shelf.jpeg);
    if (!bgr) return make_error(ErrorCode::kInternal, "final shelf frame: " + bgr.error().message);
    char caption[200];
    std::snprintf(caption, sizeof caption, "final shelf view: S=%.2f, placement check %s, %u placed by the robot",
                  m["similarity_final"].get<double>(), m["placement_check"].get<bool>() ? "passed" : "failed",
                  m["placed_by_fsm"].get<unsigned>());
    auto view = render::shelf_view_with_goal(*bgr, goal_, shelf.detections, caption);
    if (!view) return view.error();
    if (auto s = render::write_png(*view, (dir / "final_shelf.png").string()); !s) return s;
    tiles.push_back(*view);
  }
  if (auto s = render::write_png(render::contact_sheet(tiles), (dir / "contact_sheet.png").string()); !s) return s;
  const auto path = dir / "metrics.json";
  std::ofstream f(path);
  f << m.dump(2) << '\n';
  if (!f) return make_error(ErrorCode::kIo, "cannot write " + path.string());
  return {};
}

}  // namespace grasp::host_report
