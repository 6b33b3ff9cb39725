#pragma once
// A simulated camera device: at its frame rate it renders the synthetic scene from the pose
// the simulated arm holds at that instant, adds sensor noise, and hands out filled RGB24
// buffers with the capture time, as a V4L2 device would.
#include <functional>

#include "drivers/camera/frame_source.h"
#include "mocks/scene/scene_renderer.h"

namespace pd::mocks {

struct SimCameraConfig {
  double fps = 30.0;
  double noise_sigma = 2.0;   // sensor noise, 8-bit levels
  uint64_t seed = 1;
};

class SimCameraSource final : public drivers::FrameSource {
 public:
  SimCameraSource(const Clock& clock, SceneRenderer& renderer, std::function<geo::Pose()> true_camera_pose,
                  SimCameraConfig config);
  std::expected<std::optional<drivers::FrameBuffer>, std::string> dequeue(std::chrono::milliseconds timeout) override;
  std::string name() const override { return "sim-camera"; }

 private:
  const Clock& clock_;
  SceneRenderer& renderer_;
  std::function<geo::Pose()> pose_;
  SimCameraConfig config_;
  TimePoint next_capture_;
  uint32_t sequence_ = 0;
  cv::Mat frame_;
};

// Deterministic Gaussian sensor noise for frame `sequence`.
void add_sensor_noise(cv::Mat& rgb, double sigma, uint64_t seed, uint32_t sequence);

}  // namespace pd::mocks
