#include "drivers/camera/camera_driver.h"

#include <algorithm>

#include <fmt/format.h>

namespace pd::drivers {
namespace {

uint8_t clamp8(int v) { return static_cast<uint8_t>(std::clamp(v, 0, 255)); }

int bytes_per_pixel(PixelFormat f) {
  switch (f) {
    case PixelFormat::Rgb24: return 3;
    case PixelFormat::Grey: return 1;
    case PixelFormat::Yuyv: return 2;
  }
  return 0;
}

}  // namespace

std::expected<Image, std::string> to_rgb(const FrameBuffer& b) {
  const int bpp = bytes_per_pixel(b.format);
  if (b.width <= 0 || b.height <= 0 || b.stride < b.width * bpp)
    return std::unexpected(fmt::format("frame {}: bad geometry {}x{} stride {}", b.sequence, b.width, b.height, b.stride));
  if (b.format == PixelFormat::Yuyv && b.width % 2 != 0)
    return std::unexpected(fmt::format("frame {}: YUYV needs an even width, got {}", b.sequence, b.width));
  if (b.bytes.size() < static_cast<size_t>(b.stride) * b.height)
    return std::unexpected(fmt::format("frame {}: {} bytes, {} rows of stride {} need {}", b.sequence, b.bytes.size(),
                                       b.height, b.stride, static_cast<size_t>(b.stride) * b.height));
  Image img{b.width, b.height, 3, std::vector<uint8_t>(static_cast<size_t>(b.width) * b.height * 3)};
  for (int y = 0; y < b.height; ++y) {
    const uint8_t* src = b.bytes.data() + static_cast<size_t>(y) * b.stride;
    uint8_t* dst = img.pixels.data() + static_cast<size_t>(y) * b.width * 3;
    switch (b.format) {
      case PixelFormat::Rgb24: std::copy_n(src, b.width * 3, dst); break;
      case PixelFormat::Grey:
        for (int x = 0; x < b.width; ++x) dst[3 * x] = dst[3 * x + 1] = dst[3 * x + 2] = src[x];
        break;
      case PixelFormat::Yuyv:
        // BT.601 limited range, as UVC cameras send it.
        for (int x = 0; x < b.width; x += 2) {
          const int y0 = src[2 * x] - 16, u = src[2 * x + 1] - 128, y1 = src[2 * x + 2] - 16, v = src[2 * x + 3] - 128;
          for (int k = 0; k < 2; ++k) {
            const int c = 298 * (k ? y1 : y0);
            uint8_t* p = dst + 3 * (x + k);
            p[0] = clamp8((c + 409 * v + 128) >> 8);
            p[1] = clamp8((c - 100 * u - 208 * v + 128) >> 8);
            p[2] = clamp8((c + 516 * u + 128) >> 8);
          }
        }
        break;
    }
  }
  return img;
}

std::expected<std::optional<Frame>, std::string> CameraDriver::next(std::chrono::milliseconds timeout) {
  auto buffer = source_.dequeue(timeout);
  if (!buffer) return std::unexpected(fmt::format("{}: {}", source_.name(), buffer.error()));
  if (!*buffer) return std::optional<Frame>{};
  const FrameBuffer& b = **buffer;
  // A gap forward is frames lost; a step back is the device restarting its count.
  if (last_sequence_ && b.sequence > *last_sequence_ + 1) counters_.dropped += b.sequence - *last_sequence_ - 1;
  if (last_sequence_ && b.sequence <= *last_sequence_) ++counters_.sequence_resets;
  last_sequence_ = b.sequence;
  auto image = to_rgb(b);
  if (!image) {
    ++counters_.bad_buffers;
    return std::unexpected(fmt::format("{}: {}", source_.name(), image.error()));
  }
  ++counters_.frames;
  return std::optional<Frame>{Frame{std::move(*image), b.capture_time, b.sequence, camera_id_}};
}

}  // namespace pd::drivers
