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

// How a YUYV frame's Y'CbCr values map to R'G'B': the matrix (the driver's ycbcr_enc) and the
// range (its quantization), as V4L2 reports them with the defaults resolved from the
// colorspace. UVC cameras send BT.601 at limited range (Y' 16-235, Cb/Cr 16-240).
enum class YcbcrEncoding : uint8_t { Bt601, Bt709, Bt2020, Smpte240m };
struct YcbcrFormat {
  YcbcrEncoding encoding = YcbcrEncoding::Bt601;
  bool full_range = false;   // Y' and Cb/Cr over 0-255
  friend bool operator==(const YcbcrFormat&, const YcbcrFormat&) = default;
};
const char* ycbcr_encoding_name(YcbcrEncoding e);   // "BT.601", "BT.709", ...

struct FrameBuffer {
  int width = 0;
  int height = 0;
  int stride = 0;   // bytes per row (0 for compressed formats)
  PixelFormat format = PixelFormat::Rgb24;
  std::vector<uint8_t> bytes;
  TimePoint capture_time{};   // steady clock; start of exposure unless timestamp_at_end_of_frame
  uint32_t sequence = 0;
  bool timestamp_at_end_of_frame = false;   // the driver stamps when the frame ended (UVC does)
  YcbcrFormat ycbcr{};                       // YUYV only
};

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  virtual std::expected<std::optional<FrameBuffer>, std::string> dequeue(std::chrono::milliseconds timeout) = 0;
  virtual std::string name() const = 0;
};

}  // namespace pd::drivers
