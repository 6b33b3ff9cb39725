#pragma once
// The camera transport: filled buffers with the capture time, as V4L2 hands them out.
// Backends: V4l2Source (drivers/v4l2), SimCameraSource (mocks).
#include <chrono>
#include <cstdint>
#include <expected>
#include <optional>
#include <string>
#include <vector>

#include "drivers/clock.h"

namespace pd::drivers {

enum class PixelFormat { Rgb24, Grey, Yuyv, Mjpeg };

struct FrameBuffer {
  int width = 0;
  int height = 0;
  int stride = 0;   // bytes per row (0 for compressed formats)
  PixelFormat format = PixelFormat::Rgb24;
  std::vector<uint8_t> bytes;
  TimePoint capture_time{};   // steady clock; start of exposure unless timestamp_at_end_of_frame
  uint32_t sequence = 0;
  bool timestamp_at_end_of_frame = false;   // the driver stamps when the frame ended (UVC does)
};

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  virtual std::expected<std::optional<FrameBuffer>, std::string> dequeue(std::chrono::milliseconds timeout) = 0;
  virtual std::string name() const = 0;
};

}  // namespace pd::drivers
