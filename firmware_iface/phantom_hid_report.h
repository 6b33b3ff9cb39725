#pragma once
// The Phantom HID bridge's reports. The bridge is a microcontroller between the Phantom's
// encoders/amplifiers and USB; this file is its specification: the bridge firmware and the
// host driver are both written from it.
//
// Input report (id 0x01, 29 bytes, sent every servo tick at 1 kHz):
//   byte 0      report id 0x01
//   bytes 1-2   sequence counter, uint16 little-endian, +1 per report, wraps
//   byte 3      status bits (kStatus*)
//   byte 4      buttons (kButton*)
//   bytes 5-28  six int32 little-endian encoder counts: joints 1-3 (actuated), 4-6 (gimbal)
// Output report (id 0x02, 8 bytes):
//   byte 0      report id 0x02
//   bytes 1-6   three int16 little-endian joint forces/torques in milli-units (mN at the tip
//               per actuated axis), clamped by the bridge to +-kMaxForceMilliNewton
//   byte 7      flags: bit 0 motors enabled
// report_descriptor() declares exactly this layout (vendor page 0xFF00, usages below); a test
// parses it and checks every field against encode_input/encode_output.
#include <array>
#include <cstdint>
#include <expected>
#include <span>
#include <string>
#include <vector>

namespace pd::fw::phantom {

// pid.codes test ids until the bridge has its own allocation.
constexpr uint16_t kVendorId = 0x1209;
constexpr uint16_t kProductId = 0x0001;

constexpr uint8_t kInputReportId = 0x01;
constexpr uint8_t kOutputReportId = 0x02;
constexpr size_t kInputReportSize = 29;
constexpr size_t kOutputReportSize = 8;
constexpr int kJointCount = 6;

constexpr uint8_t kStatusHomed = 0x01;         // inkwell homing done since power-up
constexpr uint8_t kStatusMotorsEnabled = 0x02;
constexpr uint8_t kStatusOverheat = 0x04;
constexpr uint8_t kStatusEncoderFault = 0x08;

constexpr uint8_t kButton1 = 0x01;   // stylus front button
constexpr uint8_t kButton2 = 0x02;   // stylus rear button
constexpr uint8_t kInkwell = 0x04;   // stylus is in the inkwell

// Encoder resolution the bridge reports in (counts per joint radian).
constexpr double kActuatedCountsPerRad = 8000.0;
constexpr double kGimbalCountsPerRad = 4096.0 / (2.0 * 3.14159265358979323846);
constexpr int kMaxForceMilliNewton = 3300;

// Usages on the bridge's vendor page.
constexpr uint16_t kUsagePage = 0xFF00;
constexpr uint16_t kUsageBridge = 0x01;          // the application collection
constexpr uint16_t kUsageSequence = 0x10;
constexpr uint16_t kUsageStatusFirst = 0x20;     // 0x20 + bit number of kStatus*
constexpr uint16_t kUsageEncoderFirst = 0x30;    // 0x30 + joint index (0-5)
constexpr uint16_t kUsageForceFirst = 0x40;      // 0x40 + axis (0-2)
constexpr uint16_t kUsageMotorsEnable = 0x50;
constexpr int kStatusBits = 4;
constexpr int kButtonCount = 3;                  // Button page 1-3: front, rear, inkwell

// The name of a usage on the bridge's page ("sequence", "encoder3", ...), empty if none.
std::string usage_name(uint16_t usage_id);

// The HID report descriptor the bridge serves (USB HID 1.11 items).
const std::vector<uint8_t>& report_descriptor();

struct InputReport {
  uint16_t sequence = 0;
  uint8_t status = 0;
  uint8_t buttons = 0;
  std::array<int32_t, kJointCount> counts{};
  friend bool operator==(const InputReport&, const InputReport&) = default;
};

struct OutputReport {
  std::array<int16_t, 3> force_milli{};
  bool motors_enabled = false;
  friend bool operator==(const OutputReport&, const OutputReport&) = default;
};

std::array<uint8_t, kInputReportSize> encode_input(const InputReport& r);
std::expected<InputReport, std::string> decode_input(std::span<const uint8_t> bytes);

// Forces outside the device limit are clamped here, so no caller can send more.
std::array<uint8_t, kOutputReportSize> encode_output(const OutputReport& r);
std::expected<OutputReport, std::string> decode_output(std::span<const uint8_t> bytes);

}  // namespace pd::fw::phantom
