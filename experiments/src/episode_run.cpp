// run_episode's stepping loop: before each firmware tick the world moves to the tick's deadline,
// the emulated host takes the frames it will process (rendered by the camera twins) and its
// replies arrive when the latency model says; then the tick runs and the episode records what
// the loop did.
#include <cstdio>

#include "episode_parts.hpp"
#include "grasp/experiments/sim_config.hpp"

namespace grasp::experiments::detail {
namespace {

using control::TaskState;

std::uint64_t fold(std::uint64_t h, std::uint64_t v) noexcept {
  h ^= v + 0x9E3779B97F4A7C15ULL + (h << 6) + (h >> 2);
  return h;
}

double seconds(std::int64_t t_us) { return static_cast<double>(t_us) * 1e-6; }

// One frame the host took, with what it will reply and when.
struct InFlight {
  Ticket ticket;
  CameraId camera = CameraId::kEffector;
  std::vector<Detection> detections;
  std::vector<sim::GroundTruthBox> gt;
  image::RgbImage image;  // only when recording
  double similarity = 0.0;
};

// The emulated grasp-host and network (latency.hpp): the Pi streams, the host takes the newest
// frame whenever it is free, and each reply reaches the loop's mailboxes at its ticket's time.
class EmulatedHost {
 public:
  EmulatedHost(const EpisodeSpec& spec, Backends& b, FirmwareLoop& loop, EpisodeResult& res)
      : spec_(spec),
        b_(b),
        loop_(loop),
        res_(res),
        effector_pipe_(spec.latency, spec.seed),
        shelf_pipe_(spec.latency, spec.seed ^ 0xABCDEFULL),
        shelf_period_us_(static_cast<std::int64_t>(spec.shelf_period_s * 1e6)),
        next_shelf_us_(shelf_period_us_) {}

  // The stepper: the world to now_us, frames out, due replies in.
  Status step_to(std::int64_t now_us) {
    b_.world->step_to(now_us);
    if (effector_pipe_.capture_due(now_us)) {
      if (auto s = send_effector_frame(now_us); !s) return s;
    }
    if (spec_.kind == EpisodeKind::kSort && now_us >= next_shelf_us_ && shelf_pipe_.capture_due(now_us)) {
      next_shelf_us_ = now_us + shelf_period_us_;
      if (auto s = send_shelf_frame(now_us); !s) return s;
    }
    deliver_due(now_us);
    return {};
  }

  // Ground truth, detections and picture of the frame the loop is acting on.
  std::vector<sim::GroundTruthBox> current_gt;
  std::vector<Detection> current_dets;
  image::RgbImage current_image;
  double latest_s = -1.0;
  std::vector<double> rtt_ms, infer_ms, host_ms;

 private:
  Result<SceneDetection> detect(SceneDetector& detector) {
    return b_.world->with([&](const sim::World& w) { return detector.detect(frame_, gt_, w, loop_.queries()); });
  }

  Status send_effector_frame(std::int64_t now_us) {
    if (auto s = capture_image(*b_.effector_camera, frame_, gt_); !s) return s;
    auto d = detect(*b_.detector);
    if (!d) return d.error();
    InFlight f;
    f.ticket = effector_pipe_.on_capture(now_us, d->host_ms);
    f.detections = std::move(d->detections);
    f.gt = gt_;
    if (spec_.record_frames) f.image = frame_;
    host_ms.push_back(d->host_ms);
    in_flight_.push_back(std::move(f));
    return {};
  }

  Status send_shelf_frame(std::int64_t now_us) {
    if (auto s = capture_image(*b_.shelf_camera, frame_, gt_); !s) return s;
    auto d = detect(*b_.shelf_detector);
    if (!d) return d.error();
    InFlight f;
    f.camera = CameraId::kShelf;
    f.ticket = shelf_pipe_.on_capture(now_us, d->host_ms);
    f.similarity = perception::goal_similarity(b_.goal_boxes, d->detections).score;
    f.detections = std::move(d->detections);
    in_flight_.push_back(std::move(f));
    ++res_.shelf_frames;
    return {};
  }

  // Replies that have arrived, in order; an effector reply older than the one the loop has is
  // dropped (latest wins, as in the link's mailbox).
  void deliver_due(std::int64_t now_us) {
    for (auto it = in_flight_.begin(); it != in_flight_.end();) {
      if (it->ticket.reply_us > now_us) {
        ++it;
        continue;
      }
      link::DetectionUpdate u;
      u.capture_us = it->ticket.capture_us;
      u.received_us = it->ticket.reply_us;
      u.msg.camera = it->camera;
      if (it->camera == CameraId::kShelf) {
        u.msg.goal_similarity = it->similarity;
        loop_.deliver(u);
        latest_s = it->similarity;
      } else if (it->ticket.capture_us > delivered_capture_us_) {
        delivered_capture_us_ = it->ticket.capture_us;
        u.msg.detections = it->detections;
        loop_.deliver(u);
        rtt_ms.push_back(it->ticket.round_trip_ms());
        infer_ms.push_back(it->ticket.inference_ms);
        ++res_.frames;
        current_gt = std::move(it->gt);
        current_dets = std::move(it->detections);
        current_image = std::move(it->image);
      }
      it = in_flight_.erase(it);
    }
  }

  const EpisodeSpec& spec_;
  Backends& b_;
  FirmwareLoop& loop_;
  EpisodeResult& res_;
  HostPipeline effector_pipe_;
  HostPipeline shelf_pipe_;
  std::int64_t shelf_period_us_;
  std::int64_t next_shelf_us_;
  std::int64_t delivered_capture_us_ = control::DetectionFrame{}.capture_us;
  std::deque<InFlight> in_flight_;
  image::RgbImage frame_;
  std::vector<sim::GroundTruthBox> gt_;
};

KeyFrame key_frame(const std::string& label, std::int64_t now_us, const EmulatedHost& host,
                   const control::TickOutput& out) {
  KeyFrame k;
  k.label = label;
  k.t_s = seconds(now_us);
  k.image = host.current_image;
  k.detections = host.current_dets;
  k.has_target = out.has_target;
  k.target = out.target.box;
  k.state = std::string(control::to_string(out.state));
  return k;
}

// GRASP_BENCH_DEBUG=2: one line per frame, and the target's ground truth in the claw frame.
void print_frame(const Backends& b, const FirmwareLoop& loop, const EmulatedHost& host, std::int64_t now_us,
                 bool grasp_lift) {
  const control::TickOutput& out = loop.output();
  std::fprintf(
      stderr,
      "t=%.1f %-8s yaw %.1f pitch %.1f z %.3f tgt=%d e=(%.3f,%.3f) d=(%.1f,%.1f) box %.2f,%.2f %.2fx%.2f n=%u\n",
      seconds(now_us), std::string(control::to_string(out.state)).c_str(), out.joints[0], out.joints[1], out.joints[5],
      out.has_target ? 1 : 0, out.increment.ex, out.increment.ey, out.increment.d_yaw_deg, out.increment.d_pitch_deg,
      out.target.box.cx, out.target.box.cy, out.target.box.w, out.target.box.h, loop.last_detections().count);
  if (!grasp_lift || b.task.target_index < 0) return;
  // What the jaws would do with the target if they closed now, and which object the controller's box is on.
  b.world->with([&](const sim::World& w) {
    const auto& o = w.objects()[static_cast<std::size_t>(b.task.target_index)];
    const auto& geometry = b.world_config.arm.geometry;
    const auto chk = sim::check_capture(geometry, w.claw(), *o.spec, o.pose, geometry.max_opening_m);
    const int on = out.has_target ? match_object(out.target.box, host.current_gt) : -1;
    std::fprintf(stderr, "    gt: target d=(%.3f,%.3f,%.3f) width %.3f -> %s; box on obj %d%s roll %.1f obj_yaw %.0f\n",
                 chk.offset_m.x(), chk.offset_m.y(), chk.offset_m.z(), chk.width_m,
                 std::string(sim::to_string(chk.result)).c_str(), on, on == b.task.target_index ? " (target)" : "",
                 out.joints[2], o.yaw_rad * 57.29578);
  });
}

// GRASP_BENCH_DEBUG: the detections around a grasp.
void print_grasp_frame(const FirmwareLoop& loop, std::int64_t now_us) {
  const control::TickOutput& out = loop.output();
  std::fprintf(stderr, "t=%.1f %s target %.2f,%.2f %.2fx%.2f:", seconds(now_us),
               std::string(control::to_string(out.state)).c_str(), out.target.box.cx, out.target.box.cy,
               out.target.box.w, out.target.box.h);
  const control::DetectionFrame& dets = loop.last_detections();
  for (std::uint32_t i = 0; i < dets.count; ++i) {
    const auto& o = dets.items[i];
    std::fprintf(stderr, " [g%d %.2f,%.2f %.2fx%.2f %.2f]", o.group, o.box.cx, o.box.cy, o.box.w, o.box.h, o.logit);
  }
  std::fprintf(stderr, "\n");
}

// What the episode records after each tick, and when it ends.
class Recorder {
 public:
  Recorder(const EpisodeSpec& spec, Backends& b, FirmwareLoop& loop, EmulatedHost& host, EpisodeResult& res)
      : spec_(spec), b_(b), loop_(loop), host_(host), res_(res) {}

  // False when the episode is over.
  bool after_tick(std::int64_t now_us) {
    const control::TickOutput& out = loop_.output();
    res_.placed_by_fsm = out.placed_total;
    hash_ = fold(hash_, b_.world->with([](const sim::World& w) { return w.state_hash(); }));
    const bool new_frame = out.has(control::kFlagNewFrame);
    if (new_frame) on_new_frame(now_us, out);
    const std::string target_label =
        out.has_target && out.target.group < loop_.queries().size() ? loop_.queries()[out.target.group] : std::string();
    if (out.state != last_state_ || target_label != prev_target_) progress(now_us, out);
    bool go_on = true;
    if (out.state != last_state_) go_on = on_state_change(now_us, out);
    // The hold ends early when the FSM itself lets go (RELEASE at the place target).
    if (hold_until_us_ >= 0) go_on = holding(out.state == TaskState::kRelease ? hold_until_us_ : now_us);
    if (out.state == TaskState::kDone || out.state == TaskState::kFault) go_on = false;
    prev_target_ = target_label;
    return go_on;
  }

  [[nodiscard]] std::uint64_t hash() const noexcept { return hash_; }
  [[nodiscard]] TaskState last_state() const noexcept { return last_state_; }
  [[nodiscard]] std::size_t grasp_event_mark() const noexcept { return grasp_event_mark_; }
  [[nodiscard]] bool slipped() const noexcept { return slipped_; }

 private:
  void on_new_frame(std::int64_t now_us, const control::TickOutput& out) {
    if (spec_.on_frame) spec_.on_frame(key_frame("frame", now_us, host_, out));
    if (debug_level() >= 2) print_frame(b_, loop_, host_, now_us, spec_.kind == EpisodeKind::kGraspLift);
    if (debug_level() >= 1 &&
        (out.state == TaskState::kLift || out.state == TaskState::kGrasp || last_state_ == TaskState::kLift)) {
      print_grasp_frame(loop_, now_us);
    }
    if (!out.has_target) return;
    last_target_object_ = match_object(out.target.box, host_.current_gt);
    if (res_.first_detection_s < 0.0) {
      res_.first_detection_s = seconds(now_us);
      keep_frame("first detection", now_us, out);
    }
  }

  bool on_state_change(std::int64_t now_us, const control::TickOutput& out) {
    bool go_on = true;
    if (last_state_ == TaskState::kAlign && out.state == TaskState::kApproach && res_.aligned_s < 0.0) {
      res_.aligned_s = seconds(now_us);
    }
    if (out.state == TaskState::kAlign || out.state == TaskState::kGrasp || out.state == TaskState::kRelease) {
      keep_frame(std::string(control::to_string(out.state)), now_us, out);
    }
    if (spec_.kind == EpisodeKind::kGraspLift && out.state == TaskState::kGrasp) {
      res_.detected = last_target_object_ == b_.task.target_index;
      grasp_event_mark_ = b_.world->with([](const sim::World& w) { return w.events().size(); });
    }
    if (spec_.kind == EpisodeKind::kGraspLift && out.state == TaskState::kPlace) {
      // LIFT completed: the trial's verdict (MuJoCo: after the hold, holding()).
      const auto held = b_.world->with([](const sim::World& w) { return w.held_object(); });
      res_.lifted = held && static_cast<int>(*held) == b_.task.target_index;
      if (spec_.physics == sim::Physics::kMujoco && res_.lifted) {
        hold_until_us_ = now_us + static_cast<std::int64_t>(spec_.hold_s * 1e6);
      } else {
        go_on = false;
      }
    }
    last_state_ = out.state;
    return go_on;
  }

  // MuJoCo's hold after LIFT: the target must stay squeezed for hold_s and end up lift_min_m
  // over where it rested. False when the verdict is in.
  bool holding(std::int64_t now_us) {
    const auto [held, z_m] = b_.world->with([this](const sim::World& w) {
      const auto h = w.held_object();
      const sim::ObjectState& o = w.objects()[static_cast<std::size_t>(b_.task.target_index)];
      return std::pair{h && static_cast<int>(*h) == b_.task.target_index, o.pose.t.z()};
    });
    if (!held) {
      if (debug_level() >= 1) {
        b_.world->with([](const sim::World& w) {
          const sim::Pose c = w.claw();
          const sim::JointState q = w.joints();
          std::fprintf(stderr, "hold lost: claw %.3f %.3f %.3f opening %.4f servo claw %.3f pitch %.1f yaw %.1f\n",
                       c.t.x(), c.t.y(), c.t.z(), w.jaw_opening_m(), q.claw, q.pitch_deg, q.yaw_deg);
        });
      }
      res_.lifted = false;
      slipped_ = true;
      return false;
    }
    if (now_us < hold_until_us_) return true;
    res_.lifted = z_m - b_.target_start.t.z() >= spec_.lift_min_m;
    return false;
  }

  void progress(std::int64_t now_us, const control::TickOutput& out) {
    if (!spec_.on_progress) return;
    Progress p;
    p.t_s = seconds(now_us);
    p.state = std::string(control::to_string(out.state));
    if (out.has_target && out.target.group < loop_.queries().size()) {
      p.target = loop_.queries()[out.target.group];
      p.target_logit = out.target.logit;
    }
    p.similarity = host_.latest_s;
    p.placed = out.placed_total;
    spec_.on_progress(p);
  }

  void keep_frame(const std::string& label, std::int64_t now_us, const control::TickOutput& out) {
    if (!spec_.record_frames || host_.current_image.width == 0) return;
    if (res_.key_frames.size() >= 19) return;  // a 4 x 5 contact sheet with the final shelf view
    res_.key_frames.push_back(key_frame(label, now_us, host_, out));
  }

  const EpisodeSpec& spec_;
  Backends& b_;
  FirmwareLoop& loop_;
  EmulatedHost& host_;
  EpisodeResult& res_;
  TaskState last_state_ = TaskState::kIdle;
  std::string prev_target_;
  int last_target_object_ = -1;
  std::uint64_t hash_ = 0xCBF29CE484222325ULL;
  std::size_t grasp_event_mark_ = 0;
  std::int64_t hold_until_us_ = -1;  // MuJoCo: the hold after LIFT ends here
  bool slipped_ = false;
};

}  // namespace

int match_object(const Box& box, const std::vector<sim::GroundTruthBox>& gt) {
  int best = -1;
  double best_iou = 0.05;
  for (const auto& g : gt) {
    const double v = perception::iou(box, g.visible_box);
    if (v > best_iou) {
      best_iou = v;
      best = g.id;
    }
  }
  return best;
}

Result<RunEnd> run_loop(const EpisodeSpec& spec, Backends& b, FirmwareLoop& loop, EpisodeResult& res) {
  EmulatedHost host(spec, b, loop, res);
  Recorder recorder(spec, b, loop, host, res);
  const FirmwareLoop::Stepper stepper = [&host](std::int64_t deadline_us) { return host.step_to(deadline_us); };
  RunEnd end;
  end.limit_us = static_cast<std::int64_t>(spec.time_limit_s * 1e6);
  bool go_on = true;
  bool retasked = spec.retask_in_state.empty();
  while (go_on && loop.now_us() < end.limit_us) {
    if (auto s = loop.tick(stepper); !s) return s.error();
    go_on = recorder.after_tick(loop.now_us());
    if (!retasked && control::to_string(loop.state()) == spec.retask_in_state) {
      retasked = true;
      if (b.task.msg) {
        proto::TaskMsg again = *b.task.msg;
        ++again.task_id;
        if (auto s = loop.start_task(again); !s) return s.error();
      } else {
        loop.start_task(b.task.task, b.task.queries);
      }
    }
  }
  end.now_us = loop.now_us();
  end.last_state = recorder.last_state();
  end.grasp_event_mark = recorder.grasp_event_mark();
  end.slipped = recorder.slipped();
  res.total_s = seconds(end.now_us);
  res.final_state = std::string(control::to_string(loop.state()));
  res.trajectory_hash = recorder.hash();
  end.rtt_ms = std::move(host.rtt_ms);
  end.infer_ms = std::move(host.infer_ms);
  end.host_ms = std::move(host.host_ms);
  return end;
}

}  // namespace grasp::experiments::detail
