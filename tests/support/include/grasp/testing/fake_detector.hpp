#pragma once
// A Detector for server tests: one detection per query at a fixed box, and an optional gate
// that holds detect() until the test opens it (to make inference "slower than the frame rate"
// deterministically, without timing).
#include <condition_variable>
#include <memory>
#include <mutex>

#include "grasp/perception/detector.hpp"

namespace grasp::testing {

struct Gate {
  std::mutex mu;
  std::condition_variable cv;
  bool closed = false;
  int entered = 0;  // detect() calls that started
  void close() {
    std::lock_guard<std::mutex> l(mu);
    closed = true;
  }
  void open() {
    {
      std::lock_guard<std::mutex> l(mu);
      closed = false;
    }
    cv.notify_all();
  }
  int entered_count() {
    std::lock_guard<std::mutex> l(mu);
    return entered;
  }
};

class FakeDetector final : public perception::Detector {
 public:
  FakeDetector(Box box, std::shared_ptr<Gate> gate) : box_(box), gate_(std::move(gate)) {}
  Result<std::vector<Detection>> detect(const image::RgbImage& image, std::span<const std::string> queries) override {
    if (!image.valid()) return make_error(ErrorCode::kInvalidArgument, "fake detector: invalid image");
    if (gate_) {
      std::unique_lock<std::mutex> l(gate_->mu);
      ++gate_->entered;
      gate_->cv.notify_all();
      gate_->cv.wait(l, [&] { return !gate_->closed; });
    }
    std::vector<Detection> out;
    for (const auto& q : queries) out.push_back(Detection{q, box_, 0.9});
    return out;
  }
  [[nodiscard]] std::string_view name() const noexcept override { return "fake"; }

 private:
  Box box_;
  std::shared_ptr<Gate> gate_;
};

}  // namespace grasp::testing
