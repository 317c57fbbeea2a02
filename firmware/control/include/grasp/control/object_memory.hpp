#pragma once
// The task FSM's object memory: which objects were seen where on the table, how many attempts
// each has had, and which are given up (from every station, or from one). An object the arm
// cannot deliver stays on the table and is seen again at every sweep; without a memory a task
// would never come up empty.
//
// An object is its group plus where its box centre lies on the table (table_point.hpp, from the
// arm's view at the frame's capture time); two sightings of a group within object_match_m are
// the same object. The rules (FsmConfig::max_object_attempts and below):
//   - an attempt begins when the arm has centred on the object (begin_attempt);
//   - after max_object_attempts attempts it is given up from every station;
//   - give_up_current(station, true) gives it up from that station only (out of reach, or not
//     grasped in time): another station may do better;
//   - max_object_attempts = 0 turns the memory off (enabled() is false: nothing is remembered,
//     given up or dropped).
// The table holds kMaxRecords objects; when full, a record never attempted is overwritten first,
// else the oldest.
//
//   ObjectMemory m(cfg.fsm);
//   m.clear();                                       // new task
//   m.acquire(target, view);                         // SEARCH -> ALIGN: the object worked on
//   m.drop_given_up(frame, kept, view, station);     // SEARCH/ALIGN: candidates only
//   m.begin_attempt();                               // ALIGN -> APPROACH
//   m.end_attempt(station) / m.delivered();          // back in SEARCH / released at its place
//
// Pure and RT-safe (no allocation).

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>

#include <Eigen/Core>

#include "grasp/control/controller.hpp"
#include "grasp/control/fsm_config.hpp"
#include "grasp/control/table_point.hpp"
#include "grasp/control/types.hpp"

namespace grasp::control {

// The camera model of the object memory, from the config (mount and fields of view), and the
// view from a commanded pose (gantry, yaw, pitch; the controller's axis signs).
CameraMount camera_mount(const FsmConfig& f) noexcept;
ArmView arm_view(const JointVector& q, const ControllerConfig& c) noexcept;

class ObjectMemory {
 public:
  static constexpr std::size_t kMaxRecords = 32;

  struct Record {
    std::uint8_t group = 0;
    Eigen::Vector2d at_m = Eigen::Vector2d::Zero();  // on the table
    int attempts = 0;                                // anywhere: missed grasps and lost approaches
    std::uint32_t unreachable_from = 0;              // bit i: given up from station i
  };

  explicit ObjectMemory(const FsmConfig& f) noexcept;

  // New task: no records, no object worked on, no give-ups.
  void clear() noexcept;

  // max_object_attempts > 0.
  [[nodiscard]] bool enabled() const noexcept { return max_attempts_ > 0; }
  [[nodiscard]] std::size_t size() const noexcept { return count_; }
  [[nodiscard]] const Record& record(std::size_t i) const noexcept { return records_[i]; }

  // Where `box`, seen from `view`, lies on the table (nullopt: the ray misses the table; such a
  // sighting cannot be remembered).
  [[nodiscard]] std::optional<Eigen::Vector2d> table_point_of(const Box& box, const ArmView& view) const noexcept;

  // The record of the object of `group` at `at_m`: the nearest within object_match_m, else a new
  // one (see above for a full table). Its index.
  int find(std::uint8_t group, const Eigen::Vector2d& at_m) noexcept;
  // The record of `o` seen from `view`, or -1 if it cannot be placed on the table.
  int find(const Observation& o, const ArmView& view) noexcept;

  // The record is given up from `station`: out of attempts, or given up there.
  [[nodiscard]] bool given_up_at(const Record& r, std::uint32_t station) const noexcept;

  // Copies `in` without the boxes of objects given up at `station` (all but the one worked on),
  // all seen from `view`; returns how many were dropped. Invalid observations are kept (the
  // selector skips them).
  std::uint32_t drop_given_up(const DetectionFrame& in, DetectionFrame& out, const ArmView& view,
                              std::uint32_t station) const noexcept;

  // The object worked on (-1: none).
  [[nodiscard]] int current() const noexcept { return current_; }
  // The arm acquired `o` seen from `view`: it becomes the object worked on (-1 if it cannot be
  // placed on the table).
  void acquire(const Observation& o, const ArmView& view) noexcept { current_ = find(o, view); }
  // The same for the object of `group` at `at_m` on the table.
  void acquire(std::uint8_t group, const Eigen::Vector2d& at_m) noexcept { current_ = find(group, at_m); }
  // Centred on the object worked on: an attempt at it begins.
  void begin_attempt() noexcept;
  // The object worked on gets no more attempts: anywhere, or only from `station`. No effect when
  // the memory is off or nothing is worked on.
  void give_up_current(std::uint32_t station, bool from_this_station_only) noexcept;
  // The attempt at the object worked on ended without a delivery. Returns true when that object
  // is now given up at `station` (counted in given_up_count()).
  bool end_attempt(std::uint32_t station) noexcept;
  // The object worked on was delivered: not a give-up (its record keeps the attempt, so a
  // "delivery" of nothing cannot repeat for ever).
  void delivered() noexcept { current_ = -1; }
  // Give-ups reported by end_attempt() since clear().
  [[nodiscard]] std::uint32_t given_up_count() const noexcept { return given_up_; }

 private:
  int max_attempts_ = 0;
  double match_m_ = 0.0;
  double table_z_m_ = 0.0;
  CameraMount mount_;

  std::array<Record, kMaxRecords> records_{};
  std::size_t count_ = 0;
  std::size_t next_ = 0;  // ring position to overwrite when the table is full
  int current_ = -1;
  std::uint32_t given_up_ = 0;
};

}  // namespace grasp::control
