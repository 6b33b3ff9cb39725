#pragma once
// What the core sees of a camera: RGB images with capture time, sequence and camera id.
#include <chrono>
#include <cstdint>
#include <expected>
#include <optional>
#include <string>
#include <vector>

#include "drivers/clock.h"

namespace pd::drivers {

struct Image {
  int width = 0;
  int height = 0;
  int channels = 3;              // 3: RGB, 1: grey
  std::vector<uint8_t> pixels;   // row-major, tightly packed
};

struct Frame {
  Image image;
  TimePoint capture_time{};
  uint32_t sequence = 0;
  int camera_id = 0;
};

struct CameraCounters {
  uint64_t frames = 0;
  uint64_t dropped = 0;        // sequence gaps
  uint64_t bad_buffers = 0;    // wrong size or format
  uint64_t sequence_resets = 0;  // the sequence went backwards (device restarted)
};

class Camera {
 public:
  virtual ~Camera() = default;
  virtual std::expected<std::optional<Frame>, std::string> next(std::chrono::milliseconds timeout) = 0;
  virtual CameraCounters counters() const = 0;
};

}  // namespace pd::drivers
