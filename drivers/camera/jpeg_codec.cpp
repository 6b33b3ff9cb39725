#include "drivers/camera/jpeg_codec.h"

#include <fmt/format.h>
#include <turbojpeg.h>

namespace pd::drivers {
namespace {

// tjInit* allocates; frames come at 30 Hz per camera.
struct Handle {
  tjhandle h;
  explicit Handle(tjhandle handle) : h(handle) {}
  ~Handle() {
    if (h) tjDestroy(h);
  }
};

tjhandle compressor() {
  thread_local Handle handle(tjInitCompress());
  return handle.h;
}

Handle& decompressor_handle() {
  thread_local Handle handle(tjInitDecompress());
  return handle;
}
tjhandle decompressor() { return decompressor_handle().h; }

// The error of a failed decode, and a new decompressor for the next: libturbojpeg 2.1's
// tjDecompressHeader3 returns from an error without aborting the decompression, and the
// handle then refuses every later JPEG with that error (one damaged camera frame would stop
// the camera; tests/fuzz/jpeg_fuzz.cpp).
std::string failed_decode(tjhandle h) {
  std::string why = tjGetErrorStr2(h);
  Handle& handle = decompressor_handle();
  tjDestroy(handle.h);
  handle.h = tjInitDecompress();
  return why;
}

}  // namespace

std::expected<std::vector<uint8_t>, std::string> encode_jpeg(std::span<const uint8_t> rgb, int width, int height,
                                                             int quality) {
  tjhandle h = compressor();
  if (!h) return std::unexpected(std::string("libturbojpeg: cannot create a compressor"));
  if (width <= 0 || height <= 0 || rgb.size() != static_cast<size_t>(width) * height * 3)
    return std::unexpected(fmt::format("JPEG encode: {} bytes are not a {}x{} RGB image", rgb.size(), width, height));
  if (quality < 1 || quality > 100) return std::unexpected(fmt::format("JPEG encode: quality {} is not 1..100", quality));
  unsigned char* out = nullptr;
  unsigned long size = 0;
  if (tjCompress2(h, rgb.data(), width, 0, height, TJPF_RGB, &out, &size, TJSAMP_420, quality, TJFLAG_FASTDCT) != 0) {
    if (out) tjFree(out);
    return std::unexpected(fmt::format("JPEG encode: {}", tjGetErrorStr2(h)));
  }
  std::vector<uint8_t> bytes(out, out + size);
  tjFree(out);
  return bytes;
}

std::expected<void, std::string> decode_jpeg(std::span<const uint8_t> jpeg, int width, int height,
                                             std::vector<uint8_t>& rgb, const std::string& what) {
  tjhandle h = decompressor();
  if (!h) return std::unexpected(std::string("libturbojpeg: cannot create a decompressor"));
  if (jpeg.size() < 4 || jpeg[0] != 0xFF || jpeg[1] != 0xD8)
    return std::unexpected(fmt::format("{}: {} bytes without a JPEG start marker", what, jpeg.size()));
  int w = 0, hgt = 0, subsamp = 0, colorspace = 0;
  if (tjDecompressHeader3(h, jpeg.data(), jpeg.size(), &w, &hgt, &subsamp, &colorspace) != 0)
    return std::unexpected(fmt::format("{}: JPEG header: {}", what, failed_decode(h)));
  if (w != width || hgt != height)
    return std::unexpected(fmt::format("{}: the JPEG is {}x{}, the stream {}x{}", what, w, hgt, width, height));
  rgb.resize(static_cast<size_t>(width) * height * 3);
  // A progressive JPEG with thousands of scans costs seconds: a damaged or hostile frame.
  // A warning fails the decode anyway: it stops there, not after decoding the rest.
  if (tjDecompress2(h, jpeg.data(), jpeg.size(), rgb.data(), w, 0, hgt, TJPF_RGB,
                    TJFLAG_LIMITSCANS | TJFLAG_STOPONWARNING) != 0)
    return std::unexpected(fmt::format("{}: JPEG data: {}", what, failed_decode(h)));
  return {};
}

}  // namespace pd::drivers
