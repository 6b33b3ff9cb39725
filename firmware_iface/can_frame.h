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

// A CAN FD frame (ISO 11898-1:2015): up to 64 data bytes in the lengths a DLC can say. The WAM's
// pucks speak classic CAN only; FD frames are read and sent by the tools (candump's `ID##F..`).
constexpr uint8_t kCanFdBrs = 0x01;   // bit-rate switch (Linux CANFD_BRS)
constexpr uint8_t kCanFdEsi = 0x02;   // error state indicator (Linux CANFD_ESI)
constexpr uint8_t kCanFdMaxLen = 64;

struct CanFdFrame {
  uint32_t id = 0;
  bool extended = false;
  uint8_t flags = 0;   // kCanFdBrs | kCanFdEsi; the one hex digit candump writes after '##'
  uint8_t len = 0;     // 0..8, 12, 16, 20, 24, 32, 48 or 64
  std::array<uint8_t, kCanFdMaxLen> data{};

  std::span<const uint8_t> payload() const { return {data.data(), len}; }
  friend bool operator==(const CanFdFrame&, const CanFdFrame&) = default;
};

// The length a CAN FD controller sends for `len` data bytes: `len` itself where a DLC says it
// (0..8, 12, 16, 20, 24, 32, 48, 64), else the next one up (the rest padded). 64 past the end.
constexpr uint8_t canfd_length_for(unsigned len) {
  constexpr uint8_t kSteps[] = {8, 12, 16, 20, 24, 32, 48, 64};
  if (len <= 8) return static_cast<uint8_t>(len);
  for (uint8_t s : kSteps)
    if (len <= s) return s;
  return kCanFdMaxLen;
}

}  // namespace pd::fw
