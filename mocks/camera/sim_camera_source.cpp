#include "mocks/camera/sim_camera_source.h"

namespace pd::mocks {

void add_sensor_noise(cv::Mat& rgb, double sigma, uint64_t seed, uint32_t sequence) {
  if (sigma <= 0) return;
  cv::RNG rng(seed * 1000003ULL + sequence);
  cv::Mat noise(rgb.size(), CV_16SC3);
  rng.fill(noise, cv::RNG::NORMAL, 0, sigma);
  cv::Mat tmp;
  rgb.convertTo(tmp, CV_16SC3);
  tmp += noise;
  tmp.convertTo(rgb, CV_8UC3);
}

SimCameraSource::SimCameraSource(const Clock& clock, SceneRenderer& renderer, std::function<geo::Pose()> pose,
                                 SimCameraConfig config)
    : clock_(clock), renderer_(renderer), pose_(std::move(pose)), config_(config), next_capture_(clock.now()) {}

std::expected<std::optional<drivers::FrameBuffer>, std::string> SimCameraSource::dequeue(std::chrono::milliseconds) {
  const TimePoint now = clock_.now();
  if (now < next_capture_) return std::optional<drivers::FrameBuffer>{};
  const Duration period = from_seconds(1.0 / config_.fps);
  // One frame per period; if nobody dequeued for a while the frames in between are gone.
  const auto skipped = (now - next_capture_) / period;
  sequence_ += static_cast<uint32_t>(skipped);
  next_capture_ += (skipped + 1) * period;

  if (auto r = renderer_.render(pose_(), frame_); !r) return std::unexpected(r.error());
  add_sensor_noise(frame_, config_.noise_sigma, config_.seed, sequence_);
  drivers::FrameBuffer b;
  b.width = frame_.cols;
  b.height = frame_.rows;
  b.stride = frame_.cols * 3;
  b.format = drivers::PixelFormat::Rgb24;
  b.bytes.assign(frame_.data, frame_.data + frame_.total() * 3);
  b.capture_time = now;
  b.sequence = sequence_++;
  return std::optional<drivers::FrameBuffer>{std::move(b)};
}

}  // namespace pd::mocks
