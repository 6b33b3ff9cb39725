#pragma once
// The map on disk: a versioned binary file (magic, format version, payload length, CRC-32 of
// the payload), little-endian, keyframe images as PNG. Reading checks all of it before it
// returns a map, so a corrupt or truncated file changes nothing.
#include <expected>
#include <string>

#include "core/recon/map.h"

namespace pd::recon {

inline constexpr uint32_t kMapFormatVersion = 1;

std::expected<void, std::string> write_map(const Map& map, const std::string& path);
std::expected<Map, std::string> read_map(const std::string& path);

}  // namespace pd::recon
