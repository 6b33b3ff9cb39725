#include "mocks/camera/sim_camera_source.h"

#include <algorithm>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace pd::mocks {

namespace {
class SimCameraHandle final : public drivers::FrameSource {
 public:
  explicit SimCameraHandle(SimCameraSource& d) : d_(d), generation_(d.generation()) {}
  std::expected<std::optional<drivers::FrameBuffer>, std::string> dequeue(std::chrono::milliseconds t) override {
    if (!d_.plugged() || d_.generation() != generation_)
      return std::unexpected(std::string("sim-camera: VIDIOC_DQBUF: No such device"));
    return d_.dequeue(t);
  }
  std::string name() const override { return d_.name(); }

 private:
  SimCameraSource& d_;
  uint32_t generation_;
};
}  // namespace

std::expected<std::unique_ptr<drivers::FrameSource>, std::string> SimCameraSource::open() {
  if (!plugged_) return std::unexpected(std::string("sim-camera: open: No such file or directory"));
  return std::unique_ptr<drivers::FrameSource>(new SimCameraHandle(*this));
}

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
  if (!plugged_) return std::unexpected(std::string("sim-camera: VIDIOC_DQBUF: No such device"));
  const TimePoint now = clock_.now();
  if (now < next_capture_) return std::optional<drivers::FrameBuffer>{};
  const Duration period = from_seconds(1.0 / config_.fps);
  // One frame per period; if nobody dequeued for a while the frames in between are gone.
  const auto skipped = (now - next_capture_) / period;
  sequence_ += static_cast<uint32_t>(skipped);
  next_capture_ += (skipped + 1) * period;

  const uint32_t seq = sequence_++;
  // Lost frames and stalls: the device's counter runs on, the host sees a gap.
  if ((drop_every_ && (seq + 1) % drop_every_ == 0) || now < stalled_until_) return std::optional<drivers::FrameBuffer>{};
  if (auto r = renderer_.render(pose_(), frame_); !r) return std::unexpected(r.error());
  add_sensor_noise(frame_, config_.noise_sigma, config_.seed, seq);
  drivers::FrameBuffer b;
  b.width = frame_.cols;
  b.height = frame_.rows;
  b.format = config_.format;
  b.capture_time = now + config_.timestamp_delay;
  b.timestamp_at_end_of_frame = config_.timestamp_delay > Duration::zero();
  b.sequence = seq;
  switch (config_.format) {
    case drivers::PixelFormat::Rgb24:
      b.stride = frame_.cols * 3;
      b.bytes.assign(frame_.data, frame_.data + frame_.total() * 3);
      break;
    case drivers::PixelFormat::Grey: {
      cv::Mat grey;
      cv::cvtColor(frame_, grey, cv::COLOR_RGB2GRAY);
      b.stride = grey.cols;
      b.bytes.assign(grey.data, grey.data + grey.total());
      break;
    }
    case drivers::PixelFormat::Yuyv: {
      // BT.601 limited range, Y U Y V per pixel pair, as UVC cameras send it.
      b.stride = frame_.cols * 2;
      b.bytes.resize(static_cast<size_t>(b.stride) * frame_.rows);
      for (int y = 0; y < frame_.rows; ++y) {
        const uint8_t* src = frame_.ptr<uint8_t>(y);
        uint8_t* dst = b.bytes.data() + static_cast<size_t>(y) * b.stride;
        for (int x = 0; x + 1 < frame_.cols; x += 2) {
          auto yy = [](const uint8_t* p) { return std::clamp((66 * p[0] + 129 * p[1] + 25 * p[2] + 128) / 256 + 16, 16, 235); };
          const int r = (src[3 * x] + src[3 * x + 3]) / 2, g = (src[3 * x + 1] + src[3 * x + 4]) / 2,
                    bl = (src[3 * x + 2] + src[3 * x + 5]) / 2;
          dst[2 * x] = static_cast<uint8_t>(yy(src + 3 * x));
          dst[2 * x + 1] = static_cast<uint8_t>(std::clamp((-38 * r - 74 * g + 112 * bl + 128) / 256 + 128, 16, 240));
          dst[2 * x + 2] = static_cast<uint8_t>(yy(src + 3 * x + 3));
          dst[2 * x + 3] = static_cast<uint8_t>(std::clamp((112 * r - 94 * g - 18 * bl + 128) / 256 + 128, 16, 240));
        }
      }
      break;
    }
    case drivers::PixelFormat::Mjpeg: {
      cv::Mat bgr;
      cv::cvtColor(frame_, bgr, cv::COLOR_RGB2BGR);
      cv::imencode(".jpg", bgr, b.bytes, {cv::IMWRITE_JPEG_QUALITY, config_.jpeg_quality});
      if (corrupt_every_ && (seq + 1) % corrupt_every_ == 0)
        for (size_t i = b.bytes.size() / 2; i < b.bytes.size() - 2; ++i) b.bytes[i] = 0xFF;   // a damaged transfer
      break;
    }
  }
  return std::optional<drivers::FrameBuffer>{std::move(b)};
}

}  // namespace pd::mocks
