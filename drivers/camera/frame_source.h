#pragma once
// The camera transport: filled buffers with the capture time, as V4L2 hands them out.
// Backends: V4L2 (camera issue), SimCameraSource (mocks).
#include <chrono>
#include <cstdint>
#include <expected>
#include <optional>
#include <string>
#include <vector>

#include "drivers/clock.h"

namespace pd::drivers {

enum class PixelFormat { Rgb24, Grey, Yuyv };

struct FrameBuffer {
  int width = 0;
  int height = 0;
  int stride = 0;   // bytes per row
  PixelFormat format = PixelFormat::Rgb24;
  std::vector<uint8_t> bytes;
  TimePoint capture_time{};   // start of exposure, steady clock
  uint32_t sequence = 0;
};

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  virtual std::expected<std::optional<FrameBuffer>, std::string> dequeue(std::chrono::milliseconds timeout) = 0;
  virtual std::string name() const = 0;
};

}  // namespace pd::drivers
