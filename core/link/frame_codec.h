#pragma once
// A camera frame's pixels on the link: JPEG at the remote's configured quality (what a real
// network can carry at 30 Hz), or raw RGB (quality 0: the simulated link in tests).
#include <cstdint>
#include <expected>
#include <span>
#include <string>
#include <vector>

#include "core/link/messages.pb.h"

namespace pd::link {

std::expected<void, std::string> set_frame_pixels(msg::CameraFrame& m, std::span<const uint8_t> rgb, int width,
                                                  int height, int jpeg_quality);
// The frame's pixels as packed RGB of the size its intrinsics say, or why not.
std::expected<void, std::string> frame_pixels(const msg::CameraFrame& m, std::vector<uint8_t>& rgb);

}  // namespace pd::link
