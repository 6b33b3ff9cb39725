#pragma once
// JPEG in and out of packed 8-bit RGB, through libturbojpeg: the cameras' MJPEG and the
// link's video both go through here. One compressor and one decompressor per thread.
#include <cstdint>
#include <expected>
#include <span>
#include <string>
#include <vector>

namespace pd::drivers {

// quality 1..100; 4:2:0 chroma, as UVC cameras and browsers use.
std::expected<std::vector<uint8_t>, std::string> encode_jpeg(std::span<const uint8_t> rgb, int width, int height,
                                                             int quality);
// Decodes into `rgb` (resized to width * height * 3 bytes once the header says that size),
// refusing a JPEG of another size or one whose data is damaged (a warning still means a
// damaged picture). The error says which; `what` names the input ("frame 12").
std::expected<void, std::string> decode_jpeg(std::span<const uint8_t> jpeg, int width, int height,
                                             std::vector<uint8_t>& rgb, const std::string& what);

}  // namespace pd::drivers
