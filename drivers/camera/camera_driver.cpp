#include "drivers/camera/camera_driver.h"

#include <algorithm>
#include <array>
#include <cmath>

#include <fmt/format.h>

#include "drivers/camera/jpeg_codec.h"

namespace pd::drivers {

const char* ycbcr_encoding_name(YcbcrEncoding e) {
  switch (e) {
    case YcbcrEncoding::Bt601: return "BT.601";
    case YcbcrEncoding::Bt709: return "BT.709";
    case YcbcrEncoding::Bt2020: return "BT.2020";
    case YcbcrEncoding::Smpte240m: return "SMPTE 240M";
  }
  return "?";
}

namespace {

// Fixed-point Y'CbCr -> R'G'B' terms, scaled by 256 and rounded, one table per term, for each
// matrix and range: R = Y + 2(1-Kr) Cr, B = Y + 2(1-Kb) Cb, G = Y - (2 Kr (1-Kr) Cr + 2 Kb (1-Kb) Cb) / Kg,
// with Y, Cb, Cr normalised from their codes (limited: Y' 16-235, Cb/Cr 16-240 about 128; full:
// 0-255, as V4L2 defines the two quantizations).
struct YuvTables {
  int y[256], rv[256], gu[256], gv[256], bu[256];
  uint8_t clip_table[1024];   // (value >> 8) + 384 -> 0..255
  uint8_t clip(int v) const { return clip_table[(v >> 8) + 384]; }
};

YuvTables make_tables(double kr, double kb, bool full) {
  YuvTables t{};
  const double kg = 1.0 - kr - kb;
  const double y_scale = full ? 1.0 : 255.0 / 219.0, y_offset = full ? 0.0 : 16.0;
  const double c_scale = full ? 1.0 : 255.0 / 224.0;
  for (int i = 0; i < 256; ++i) {
    const double c = (i - 128) * c_scale;
    t.y[i] = static_cast<int>(std::lround(256.0 * y_scale * (i - y_offset))) + 128;   // + 128: rounds at >> 8
    t.rv[i] = static_cast<int>(std::lround(256.0 * 2.0 * (1.0 - kr) * c));
    t.gu[i] = static_cast<int>(std::lround(-256.0 * 2.0 * kb * (1.0 - kb) / kg * c));
    t.gv[i] = static_cast<int>(std::lround(-256.0 * 2.0 * kr * (1.0 - kr) / kg * c));
    t.bu[i] = static_cast<int>(std::lround(256.0 * 2.0 * (1.0 - kb) * c));
  }
  for (int i = 0; i < 1024; ++i) t.clip_table[i] = static_cast<uint8_t>(std::clamp(i - 384, 0, 255));
  return t;
}

const YuvTables& yuv_tables(YcbcrFormat f) {
  // Kr, Kb of each matrix (ITU-R BT.601, BT.709, BT.2020 non-constant luminance; SMPTE 240M).
  static const std::array<YuvTables, 8> tables = [] {
    std::array<YuvTables, 8> t{};
    const std::array<std::pair<double, double>, 4> k = {{{0.299, 0.114}, {0.2126, 0.0722}, {0.2627, 0.0593}, {0.212, 0.087}}};
    for (size_t e = 0; e < 4; ++e)
      for (int full = 0; full < 2; ++full) t[2 * e + full] = make_tables(k[e].first, k[e].second, full);
    return t;
  }();
  return tables[2 * static_cast<size_t>(f.encoding) + (f.full_range ? 1 : 0)];
}

int bytes_per_pixel(PixelFormat f) {
  switch (f) {
    case PixelFormat::Rgb24: return 3;
    case PixelFormat::Grey: return 1;
    case PixelFormat::Yuyv: return 2;
    case PixelFormat::Mjpeg: return 0;
  }
  return 0;
}

// MJPEG as UVC cameras send it. libjpeg-turbo fills in the standard Huffman tables when a
// frame omits them (UVC's MJPEG does), so such frames decode as they are.
std::expected<Image, std::string> decode_mjpeg(const FrameBuffer& b) {
  Image img{b.width, b.height, 3, {}};
  if (auto r = decode_jpeg(b.bytes, b.width, b.height, img.pixels, fmt::format("frame {}", b.sequence)); !r)
    return std::unexpected(r.error());
  return img;
}

}  // namespace

std::expected<Image, std::string> to_rgb(const FrameBuffer& b) {
  if (b.format == PixelFormat::Mjpeg) return decode_mjpeg(b);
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
      case PixelFormat::Yuyv: {
        // The matrix and range the driver reported, through tables (no multiplies per pixel).
        const YuvTables& t = yuv_tables(b.ycbcr);
        for (int x = 0; x < b.width; x += 2) {
          const int y0 = t.y[src[2 * x]], u = src[2 * x + 1], y1 = t.y[src[2 * x + 2]], v = src[2 * x + 3];
          const int r = t.rv[v], g = t.gu[u] + t.gv[v], bb = t.bu[u];
          uint8_t* p = dst + 3 * x;
          p[0] = t.clip(y0 + r), p[1] = t.clip(y0 + g), p[2] = t.clip(y0 + bb);
          p[3] = t.clip(y1 + r), p[4] = t.clip(y1 + g), p[5] = t.clip(y1 + bb);
        }
        break;
      }
      case PixelFormat::Mjpeg: break;   // decoded above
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
