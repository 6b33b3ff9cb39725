#pragma once
// The map on disk: a versioned binary file (magic, format version, payload length, CRC-32 of
// the payload), little-endian, keyframe images as PNG. Reading checks all of it before it
// returns a map, so a corrupt or truncated file changes nothing.
#include <expected>
#include <functional>
#include <string>

#include <opencv2/core.hpp>

#include "core/recon/map.h"

namespace pd::recon {

// Version 1 holds every keyframe's image; version 2 either holds them (as version 1) or names
// them by keyframe id in a keyframe store (the paper's disk tier: core/store), which holds each
// image once, written once, so a save writes only the points and the keyframes' geometry.
// Version 1 files still read.
inline constexpr uint32_t kMapFormatVersion = 2;

// Where the keyframes' images are when the map file does not hold them.
struct KeyframeImages {
  // Makes the keyframe's image durable (already there: nothing to do); called for every
  // keyframe, before the file that names it is written.
  std::function<std::expected<void, std::string>(const Keyframe&)> keep;
  // The image of a keyframe the file names: RGB (CV_8UC3) or grey (CV_8UC1).
  std::function<std::expected<cv::Mat, std::string>(KeyframeId)> fetch;
};

// images == nullptr: the file holds the images; otherwise they go through images->keep.
std::expected<void, std::string> write_map(const Map& map, const std::string& path,
                                           const KeyframeImages* images = nullptr);
// A file that names its images in a store needs `images` (its fetch); one that holds them
// does not.
std::expected<Map, std::string> read_map(const std::string& path, const KeyframeImages* images = nullptr);

}  // namespace pd::recon
