#include "core/link/frame_codec.h"

#include <fmt/format.h>

#include "drivers/camera/jpeg_codec.h"

namespace pd::link {

std::expected<void, std::string> set_frame_pixels(msg::CameraFrame& m, std::span<const uint8_t> rgb, int width,
                                                  int height, int jpeg_quality) {
  if (jpeg_quality <= 0) {
    m.set_encoding(msg::CameraFrame::RAW_RGB8);
    m.set_data(rgb.data(), rgb.size());
    return {};
  }
  auto jpeg = drivers::encode_jpeg(rgb, width, height, jpeg_quality);
  if (!jpeg) return std::unexpected(jpeg.error());
  m.set_encoding(msg::CameraFrame::JPEG);
  m.set_data(jpeg->data(), jpeg->size());
  return {};
}

std::expected<void, std::string> frame_pixels(const msg::CameraFrame& m, std::vector<uint8_t>& rgb) {
  const int64_t w = m.intrinsics().width(), h = m.intrinsics().height();
  if (w <= 0 || h <= 0 || w > 8192 || h > 8192)
    return std::unexpected(fmt::format("frame {}: {}x{} is not a camera image size", m.sequence(), w, h));
  const auto* data = reinterpret_cast<const uint8_t*>(m.data().data());
  switch (m.encoding()) {
    case msg::CameraFrame::RAW_RGB8:
      if (m.data().size() != static_cast<size_t>(w * h * 3))
        return std::unexpected(fmt::format("frame {}: {} bytes for {}x{} RGB", m.sequence(), m.data().size(), w, h));
      rgb.assign(data, data + m.data().size());
      return {};
    case msg::CameraFrame::JPEG:
      return drivers::decode_jpeg({data, m.data().size()}, static_cast<int>(w), static_cast<int>(h), rgb,
                                  fmt::format("frame {}", m.sequence()));
    default:
      return std::unexpected(fmt::format("frame {}: encoding {} is not RGB or JPEG", m.sequence(),
                                         static_cast<int>(m.encoding())));
  }
}

}  // namespace pd::link
