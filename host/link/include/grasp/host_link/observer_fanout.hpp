#pragma once
// Several ServerObservers behind the server's one (the task report, the MCAP recorder, the live
// view): each call goes to every observer in the order they were added.
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "grasp/host_link/server.hpp"

namespace grasp::host_link {

class ObserverFanout final : public ServerObserver {
 public:
  void add(std::shared_ptr<ServerObserver> o) {
    if (o) observers_.push_back(std::move(o));
  }
  [[nodiscard]] bool empty() const noexcept { return observers_.empty(); }

  void on_frame(const FrameRecord& r) noexcept override {
    for (auto& o : observers_) o->on_frame(r);
  }
  void on_telemetry(const std::string& robot, const proto::TelemetryMsg& t) noexcept override {
    for (auto& o : observers_) o->on_telemetry(robot, t);
  }
  void on_session_up(const std::string& robot) noexcept override {
    for (auto& o : observers_) o->on_session_up(robot);
  }
  void on_session_down(const std::string& robot, const std::string& why) noexcept override {
    for (auto& o : observers_) o->on_session_down(robot, why);
  }
  void on_task(const std::string& robot, const proto::TaskMsg& task) noexcept override {
    for (auto& o : observers_) o->on_task(robot, task);
  }

 private:
  std::vector<std::shared_ptr<ServerObserver>> observers_;  // fixed before the server starts
};

}  // namespace grasp::host_link
