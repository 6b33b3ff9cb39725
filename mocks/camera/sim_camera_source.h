#pragma once
// A simulated camera device: at its frame rate it renders the synthetic scene (through the
// calibrated lens model, distortion included) from the pose the simulated arm holds at that
// instant, adds sensor noise, and hands out filled buffers in the device's format (RGB24,
// GREY, YUYV, or MJPEG as UVC cameras send it) with the capture time, as a V4L2 device would.
// Fault knobs: dropped frames, corrupt MJPEG, a stalled stream, unplugging and return.
#include <functional>

#include "drivers/camera/frame_source.h"
#include "mocks/scene/scene_renderer.h"

namespace pd::mocks {

struct SimCameraConfig {
  double fps = 30.0;
  double noise_sigma = 2.0;   // sensor noise, 8-bit levels
  uint64_t seed = 1;
  drivers::PixelFormat format = drivers::PixelFormat::Rgb24;
  int jpeg_quality = 85;
  // Stamped this long after the exposure (a UVC camera stamps the end of the frame).
  Duration timestamp_delay{};
};

class SimCameraSource final : public drivers::FrameSource {
 public:
  SimCameraSource(const Clock& clock, SceneRenderer& renderer, std::function<geo::Pose()> true_camera_pose,
                  SimCameraConfig config);
  std::expected<std::optional<drivers::FrameBuffer>, std::string> dequeue(std::chrono::milliseconds timeout) override;
  std::string name() const override { return "sim-camera"; }

  void drop_every(uint32_t n) { drop_every_ = n; }          // every n-th frame never arrives
  void corrupt_every(uint32_t n) { corrupt_every_ = n; }    // every n-th MJPEG frame damaged
  void stall_until(TimePoint t) { stalled_until_ = t; }     // no frames (the sequence runs on)
  void unplug() { plugged_ = false; }
  void plug() {
    if (!plugged_) ++generation_, plugged_ = true, sequence_ = 0, next_capture_ = clock_.now();
  }
  bool plugged() const { return plugged_; }
  uint32_t generation() const { return generation_; }
  // A handle as opening the device gives: it fails once the device is unplugged and stays
  // dead after it returns (reopen for a new one), like a V4L2 file descriptor.
  std::expected<std::unique_ptr<drivers::FrameSource>, std::string> open();

 private:
  const Clock& clock_;
  SceneRenderer& renderer_;
  std::function<geo::Pose()> pose_;
  SimCameraConfig config_;
  TimePoint next_capture_;
  uint32_t sequence_ = 0;
  cv::Mat frame_;
  uint32_t drop_every_ = 0, corrupt_every_ = 0;
  TimePoint stalled_until_{};
  bool plugged_ = true;
  uint32_t generation_ = 1;
};

// Deterministic Gaussian sensor noise for frame `sequence`.
void add_sensor_noise(cv::Mat& rgb, double sigma, uint64_t seed, uint32_t sequence);

}  // namespace pd::mocks
