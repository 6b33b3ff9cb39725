#pragma once
// A classic CAN frame as it crosses the wire (11-bit or 29-bit id, up to 8 data bytes).
// Plain data so that drivers, mocks and tools share one representation.
#include <array>
#include <cstdint>
#include <span>

namespace pd::fw {

struct CanFrame {
  uint32_t id = 0;           // 11-bit standard or 29-bit extended identifier
  uint8_t len = 0;           // data length code, 0..8
  std::array<uint8_t, 8> data{};
  bool extended = false;     // 29-bit identifier
  bool remote = false;       // remote transmission request
  bool error = false;        // an error frame (id carries the error class)

  std::span<const uint8_t> payload() const { return {data.data(), len}; }
  friend bool operator==(const CanFrame&, const CanFrame&) = default;
};

}  // namespace pd::fw
