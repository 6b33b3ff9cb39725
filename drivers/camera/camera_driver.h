#pragma once
// Turns a FrameSource's buffers into RGB frames: format conversion, drop counting.
#include "drivers/camera/camera.h"
#include "drivers/camera/frame_source.h"

namespace pd::drivers {

class CameraDriver final : public Camera {
 public:
  CameraDriver(FrameSource& source, int camera_id) : source_(source), camera_id_(camera_id) {}
  std::expected<std::optional<Frame>, std::string> next(std::chrono::milliseconds timeout) override;
  CameraCounters counters() const override { return counters_; }

 private:
  FrameSource& source_;
  int camera_id_;
  CameraCounters counters_;
  std::optional<uint32_t> last_sequence_;
};

// Converts one buffer to RGB; fails naming what is wrong with it.
std::expected<Image, std::string> to_rgb(const FrameBuffer& b);

}  // namespace pd::drivers
