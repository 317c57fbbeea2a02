#include "mujoco_engine.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include <mujoco/mujoco.h>

#include "grasp/sim/mjcf.hpp"

namespace grasp::sim {

namespace {

// The arm's joints in actuator order (mjcf.cpp's add_actuators).
constexpr std::array<std::string_view, 8> kJoints = {kMjGantryX, kMjGantryY, kMjGantryZ, kMjYaw,
                                                     kMjPitch,   kMjRoll,    kMjFingerL, kMjFingerR};
constexpr std::size_t kFingerL = 6, kFingerR = 7;

struct ModelDeleter {
  void operator()(mjModel* m) const noexcept { mj_deleteModel(m); }
};
struct DataDeleter {
  void operator()(mjData* d) const noexcept { mj_deleteData(d); }
};

Result<mjModel*> load_model(const std::string& xml) {
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  if (mj_makeEmptyFileVFS(vfs.get(), "scene.xml", static_cast<int>(xml.size())) != 0) {
    mj_deleteVFS(vfs.get());
    return make_error(ErrorCode::kInternal, "physics: mujoco: cannot make the model's in-memory file");
  }
  const int f = mj_findFileVFS(vfs.get(), "scene.xml");
  std::memcpy(vfs->filedata[f], xml.data(), xml.size());
  std::array<char, 1024> err{};
  mjModel* m = mj_loadXML("scene.xml", vfs.get(), err.data(), static_cast<int>(err.size()));
  mj_deleteVFS(vfs.get());
  if (m == nullptr)
    return make_error(ErrorCode::kInvalidArgument, std::string("physics: mujoco: the scene's model: ") + err.data());
  return m;
}

class MujocoEngine final : public PhysicsEngine {
 public:
  MujocoEngine(const WorldConfig& cfg, mjModel* m) : g_(cfg.arm.geometry), shelf_(cfg.shelf), p_(cfg.mujoco), m_(m) {
    d_.reset(mj_makeData(m_.get()));
  }

  Status init(const SimArm& arm, SceneState& s);

  [[nodiscard]] Physics kind() const noexcept override { return Physics::kMujoco; }
  void substep(const SimArm& arm, double prev_open_m, double dt_s, SceneState& s) noexcept override;
  [[nodiscard]] Pose claw(const SimArm& arm) const override;
  [[nodiscard]] double jaw_opening_m(const SimArm& arm, const SceneState& s) const noexcept override;
  void reset_arm(const SimArm& arm, SceneState& s) noexcept override;
  void place_object(std::size_t index, SceneState& s) noexcept override;
  [[nodiscard]] std::uint32_t arm_scenery_contacts() const noexcept override { return arm_hits_; }

 private:
  // The actuator targets of the servos' state (joint units: m, rad; fingers: travel each).
  [[nodiscard]] std::array<double, 8> targets(const SimArm& arm) const noexcept;
  void set_arm_qpos(const std::array<double, 8>& q) noexcept;
  void step_physics(const std::array<double, 8>& q_ref, const std::array<double, 8>& v_ref) noexcept;
  void read_contacts() noexcept;
  void read_objects(SceneState& s) noexcept;
  void update_grasp(const SimArm& arm, double prev_open_m, SceneState& s, double dt_s) noexcept;
  [[nodiscard]] Pose body_pose(int body) const noexcept;
  void set_object_pose(std::size_t i, const Pose& p) noexcept;

  ArmGeometry g_;
  ShelfGeometry shelf_;
  MujocoParams p_;
  std::unique_ptr<mjModel, ModelDeleter> m_;
  std::unique_ptr<mjData, DataDeleter> d_;
  std::array<int, 8> qadr_{}, dadr_{};
  int claw_site_ = -1;
  int finger_body_[2] = {-1, -1};
  std::vector<int> object_body_;     // objects[i] -> body id
  std::vector<int> body_object_;     // body id -> object index, -1 = not an object
  std::vector<std::uint8_t> touch_;  // per object: bit 0 left finger, bit 1 right finger
  std::vector<int> resting_on_;      // per object: the object under it, -1 none
  std::array<double, 8> q_ref_prev_{};
  double owed_s_ = 0.0;
  double lost_s_ = 0.0;  // time the held object has not been squeezed by both fingers
  double closing_start_open_m_ = 0.0;
  bool closing_ = false;
  bool arm_touching_scenery_ = false;
  std::uint32_t arm_hits_ = 0;
};

Status MujocoEngine::init(const SimArm& arm, SceneState& s) {
  for (std::size_t k = 0; k < kJoints.size(); ++k) {
    const int j = mj_name2id(m_.get(), mjOBJ_JOINT, std::string(kJoints[k]).c_str());
    if (j < 0) return make_error(ErrorCode::kInternal, "physics: mujoco: no joint " + std::string(kJoints[k]));
    qadr_[k] = m_->jnt_qposadr[j];
    dadr_[k] = m_->jnt_dofadr[j];
  }
  claw_site_ = mj_name2id(m_.get(), mjOBJ_SITE, "claw");
  finger_body_[0] = mj_name2id(m_.get(), mjOBJ_BODY, "finger_l");
  finger_body_[1] = mj_name2id(m_.get(), mjOBJ_BODY, "finger_r");
  body_object_.assign(static_cast<std::size_t>(m_->nbody), -1);
  for (std::size_t i = 0; i < s.objects.size(); ++i) {
    const int b = mj_name2id(m_.get(), mjOBJ_BODY, ("object" + std::to_string(i)).c_str());
    if (b < 0) return make_error(ErrorCode::kInternal, "physics: mujoco: no body object" + std::to_string(i));
    object_body_.push_back(b);
    body_object_[static_cast<std::size_t>(b)] = static_cast<int>(i);
  }
  touch_.assign(s.objects.size(), 0);
  resting_on_.assign(s.objects.size(), -1);
  // Objects settle onto the table before time starts (their poses sit exactly on its top).
  const std::array<double, 8> q = targets(arm);
  set_arm_qpos(q);
  q_ref_prev_ = q;
  const std::array<double, 8> still{};
  const auto settle_steps = static_cast<int>(std::lround(p_.settle_s / p_.timestep_s));
  for (int k = 0; k < settle_steps; ++k) step_physics(q, still);
  arm_hits_ = 0;
  arm_touching_scenery_ = false;
  read_contacts();
  read_objects(s);
  return {};
}

std::array<double, 8> MujocoEngine::targets(const SimArm& arm) const noexcept {
  const JointState j = arm.joints();
  const double travel = 0.5 * (g_.max_opening_m - g_.opening_m(j.claw));
  return {j.gantry_x_m,           j.gantry_y_m, j.gantry_z_m, deg_to_rad(j.yaw_deg), deg_to_rad(j.pitch_deg),
          deg_to_rad(j.roll_deg), travel,       travel};
}

void MujocoEngine::set_arm_qpos(const std::array<double, 8>& q) noexcept {
  for (std::size_t k = 0; k < q.size(); ++k) {
    d_->qpos[qadr_[k]] = q[k];
    d_->qvel[dadr_[k]] = 0.0;
  }
  mj_forward(m_.get(), d_.get());
}

void MujocoEngine::step_physics(const std::array<double, 8>& q_ref, const std::array<double, 8>& v_ref) noexcept {
  for (std::size_t k = 0; k < q_ref.size(); ++k) {
    d_->ctrl[k] = q_ref[k];
    // A servo holds its pose against gravity; its rate is fed forward through the joint's damping.
    d_->qfrc_applied[dadr_[k]] = d_->qfrc_bias[dadr_[k]] + m_->dof_damping[dadr_[k]] * v_ref[k];
  }
  mj_step(m_.get(), d_.get());
}

void MujocoEngine::read_contacts() noexcept {
  std::fill(touch_.begin(), touch_.end(), 0);
  std::fill(resting_on_.begin(), resting_on_.end(), -1);
  bool arm_scenery = false;
  auto is_arm = [this](int b) { return b != 0 && body_object_[static_cast<std::size_t>(b)] < 0; };
  for (int c = 0; c < d_->ncon; ++c) {
    const mjContact& con = d_->contact[c];
    if (con.dist > 0.0) continue;
    const int b1 = m_->geom_bodyid[con.geom1], b2 = m_->geom_bodyid[con.geom2];
    const int o1 = body_object_[static_cast<std::size_t>(b1)], o2 = body_object_[static_cast<std::size_t>(b2)];
    if ((b1 == 0 && is_arm(b2)) || (b2 == 0 && is_arm(b1))) arm_scenery = true;
    for (int side = 0; side < 2; ++side) {
      if (b1 == finger_body_[side] && o2 >= 0) touch_[static_cast<std::size_t>(o2)] |= 1U << side;
      if (b2 == finger_body_[side] && o1 >= 0) touch_[static_cast<std::size_t>(o1)] |= 1U << side;
    }
    if (o1 >= 0 && o2 >= 0) {
      // The upper one rests on the lower one.
      const double z1 = d_->xipos[3 * b1 + 2], z2 = d_->xipos[3 * b2 + 2];
      if (z1 > z2)
        resting_on_[static_cast<std::size_t>(o1)] = o2;
      else
        resting_on_[static_cast<std::size_t>(o2)] = o1;
    }
  }
  if (arm_scenery && !arm_touching_scenery_) ++arm_hits_;
  arm_touching_scenery_ = arm_scenery;
}

Pose MujocoEngine::body_pose(int body) const noexcept {
  Pose p;
  const mjtNum* x = d_->xpos + 3 * body;
  const mjtNum* r = d_->xmat + 9 * body;
  p.t = {x[0], x[1], x[2]};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) p.R(i, j) = r[3 * i + j];
  return p;
}

void MujocoEngine::read_objects(SceneState& s) noexcept {
  for (std::size_t i = 0; i < s.objects.size(); ++i) {
    ObjectState& o = s.objects[i];
    o.pose = body_pose(object_body_[i]);
    o.yaw_rad = std::atan2(o.pose.R(1, 0), o.pose.R(0, 0));
    o.on_object = resting_on_[i];
    if (s.held && *s.held == i) {
      o.support = Support::kHeld;
      o.shelf = -1;
      continue;
    }
    const Eigen::Vector3d centre = o.pose.apply(o.spec->centre_m());
    if (auto k = shelf_.compartment_at(centre)) {
      o.support = Support::kShelf;
      o.shelf = *k;
    } else {
      // Below the table top (and outside the shelf) it has fallen off.
      o.support = centre.z() < -0.05 ? Support::kFloor : Support::kTable;
      o.shelf = -1;
    }
  }
}

void MujocoEngine::update_grasp(const SimArm& arm, double prev_open_m, SceneState& s, double dt_s) noexcept {
  const double servo_open = g_.opening_m(arm.joints().claw);
  if (servo_open < prev_open_m && !closing_) {
    closing_ = true;
    closing_start_open_m_ = prev_open_m;
  } else if (servo_open >= prev_open_m) {
    closing_ = false;
  }
  const Pose c = claw(arm);
  if (s.held) {
    const std::size_t h = *s.held;
    lost_s_ = touch_[h] == 3 ? 0.0 : lost_s_ + dt_s;
    if (lost_s_ < p_.release_after_s) return;
    s.held.reset();
    read_objects(s);
    const ObjectState& o = s.objects[h];
    s.push_event(
        GraspEvent{GraspEvent::Kind::kReleased, s.now_us, static_cast<int>(h), {}, o.support, o.shelf, o.on_object});
    return;
  }
  // Squeezed by both fingers: the nearest such object to the jaw midpoint is held.
  int best = -1;
  double best_d = 1e9;
  CaptureCheck best_check;
  for (std::size_t i = 0; i < s.objects.size(); ++i) {
    const ObjectState& o = s.objects[i];
    const CaptureCheck chk = check_capture(g_, c, *o.spec, o.pose, std::max(closing_start_open_m_, prev_open_m));
    const double d = chk.offset_m.norm();
    if (touch_[i] == 3 && (best < 0 || touch_[static_cast<std::size_t>(best)] != 3 || d < best_d)) {
      best = static_cast<int>(i);
      best_d = d;
      best_check = chk;
    } else if ((best < 0 || touch_[static_cast<std::size_t>(best)] != 3) && d < best_d) {
      best = static_cast<int>(i);
      best_d = d;
      best_check = chk;
    }
  }
  if (best >= 0 && touch_[static_cast<std::size_t>(best)] == 3) {
    s.held = static_cast<std::size_t>(best);
    lost_s_ = 0.0;
    best_check.result = CaptureResult::kCaptured;
    s.objects[*s.held].support = Support::kHeld;
    s.objects[*s.held].shelf = -1;
    s.push_event(GraspEvent{GraspEvent::Kind::kCaptured, s.now_us, best, best_check, Support::kHeld, -1});
    return;
  }
  if (closing_ && servo_open < g_.min_grip_m && prev_open_m >= g_.min_grip_m) {
    // Closed on nothing it holds: the nearest object's geometric reason.
    s.push_event(
        GraspEvent{GraspEvent::Kind::kMissed, s.now_us, best_d < 0.15 ? best : -1, best_check, Support::kTable, -1});
  }
}

void MujocoEngine::substep(const SimArm& arm, double prev_open_m, double dt_s, SceneState& s) noexcept {
  const std::array<double, 8> q_ref = targets(arm);
  std::array<double, 8> v_ref{};
  for (std::size_t k = 0; k < q_ref.size(); ++k) v_ref[k] = dt_s > 0.0 ? (q_ref[k] - q_ref_prev_[k]) / dt_s : 0.0;
  q_ref_prev_ = q_ref;
  owed_s_ += dt_s;
  while (owed_s_ >= 0.5 * p_.timestep_s) {
    step_physics(q_ref, v_ref);
    owed_s_ -= p_.timestep_s;
  }
  // Poses of the state the steps ended in (mj_step leaves them one step behind).
  mj_kinematics(m_.get(), d_.get());
  read_contacts();
  update_grasp(arm, prev_open_m, s, dt_s);
  read_objects(s);
}

Pose MujocoEngine::claw(const SimArm& /*arm*/) const {
  Pose p;
  const mjtNum* x = d_->site_xpos + 3 * claw_site_;
  const mjtNum* r = d_->site_xmat + 9 * claw_site_;
  p.t = {x[0], x[1], x[2]};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) p.R(i, j) = r[3 * i + j];
  return p;
}

double MujocoEngine::jaw_opening_m(const SimArm& /*arm*/, const SceneState& /*s*/) const noexcept {
  return std::max(0.0, g_.max_opening_m - d_->qpos[qadr_[kFingerL]] - d_->qpos[qadr_[kFingerR]]);
}

void MujocoEngine::set_object_pose(std::size_t i, const Pose& p) noexcept {
  const int j = m_->body_jntadr[object_body_[i]];
  mjtNum* q = d_->qpos + m_->jnt_qposadr[j];
  const Eigen::Quaterniond r(p.R);
  q[0] = p.t.x();
  q[1] = p.t.y();
  q[2] = p.t.z();
  q[3] = r.w();
  q[4] = r.x();
  q[5] = r.y();
  q[6] = r.z();
  std::fill(d_->qvel + m_->jnt_dofadr[j], d_->qvel + m_->jnt_dofadr[j] + 6, 0.0);
}

void MujocoEngine::reset_arm(const SimArm& arm, SceneState& s) noexcept {
  // A held object goes with the claw, as it would if the arm had moved there holding it.
  std::optional<Pose> rel;
  if (s.held) rel = claw(arm).inverse() * s.objects[*s.held].pose;
  const std::array<double, 8> q = targets(arm);
  if (rel) {
    // Keep the fingers where they squeeze it.
    set_arm_qpos({q[0], q[1], q[2], q[3], q[4], q[5], d_->qpos[qadr_[kFingerL]], d_->qpos[qadr_[kFingerR]]});
    set_object_pose(*s.held, claw(arm) * *rel);
  } else {
    set_arm_qpos(q);
  }
  q_ref_prev_ = q;
  closing_ = false;
  mj_forward(m_.get(), d_.get());
  read_contacts();
  read_objects(s);
}

void MujocoEngine::place_object(std::size_t index, SceneState& s) noexcept {
  if (index >= object_body_.size()) return;
  set_object_pose(index, s.objects[index].pose);
  mj_forward(m_.get(), d_.get());
  read_contacts();
  read_objects(s);
}

}  // namespace

Result<std::unique_ptr<PhysicsEngine>> make_mujoco_engine(const WorldConfig& cfg, const SimArm& arm, SceneState& s) {
  auto m = load_model(scene_mjcf(cfg, s.objects));
  if (!m) return m.error();
  auto engine = std::make_unique<MujocoEngine>(cfg, *m);
  if (auto st = engine->init(arm, s); !st) return st.error();
  return std::unique_ptr<PhysicsEngine>(std::move(engine));
}

}  // namespace grasp::sim
