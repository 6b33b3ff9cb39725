#pragma once
// The newest view the view thread rendered, handed to the window thread, which shows it as
// many times as the display refreshes (each time re-latched to the operator's newest pose).
#include <mutex>
#include <optional>
#include <string>

#include <opencv2/core.hpp>

#include "core/geometry/pose.h"
#include "core/predict/predictor.h"
#include "drivers/clock.h"

namespace pd::console {

struct RenderedView {
  uint64_t serial = 0;             // 0: none yet
  cv::Mat shown;                   // the chosen mode's image, for T_world_rendered
  cv::Mat delayed;                 // the newest frame as it arrived (raw delayed video)
  geo::Pose T_world_rendered = geo::Pose::Identity();
  geo::Pose T_world_frame = geo::Pose::Identity();   // the camera's at the newest frame's capture
  TimePoint pose_sampled{};        // when the master sample behind that pose was read
  std::optional<TimePoint> frame_captured;   // the newest frame's capture, in this site's clock
  predict::Mode mode = predict::Mode::Delayed;
  std::string reason;
  // The model it was drawn from (the window reads these, not the model: taking the model
  // waits while an update is being applied).
  uint64_t model_version = 0;
  size_t points = 0, keyframes = 0, facets = 0;
  // The operator's mode requests the view thread had taken when it drew this view (set by
  // put): fewer than ViewSlot::mode_requests(), and the newest request is not in it yet.
  uint64_t mode_requests = 0;
};

class ViewSlot {
 public:
  void put(RenderedView v) {
    std::lock_guard lock(mutex_);
    v.serial = ++serial_;
    v.mode_requests = taken_;
    view_ = std::move(v);
  }
  // A copy of the newest (images shared, not copied: the view thread writes new buffers).
  RenderedView get() const {
    std::lock_guard lock(mutex_);
    return view_;
  }
  // Requests from the window to the view thread: the operator forced a mode.
  void request_mode(std::optional<predict::Mode> m) {
    std::lock_guard lock(mutex_);
    mode_request_ = m;
    has_request_ = true;
    ++requests_;
  }
  // The view thread, before it draws a view (the views it puts after carry the count).
  std::optional<std::optional<predict::Mode>> take_mode_request() {
    std::lock_guard lock(mutex_);
    if (!has_request_) return std::nullopt;
    has_request_ = false;
    taken_ = requests_;
    return mode_request_;
  }
  uint64_t mode_requests() const {
    std::lock_guard lock(mutex_);
    return requests_;
  }

 private:
  mutable std::mutex mutex_;
  RenderedView view_;
  uint64_t serial_ = 0;
  uint64_t requests_ = 0, taken_ = 0;
  std::optional<predict::Mode> mode_request_;
  bool has_request_ = false;
};

}  // namespace pd::console
