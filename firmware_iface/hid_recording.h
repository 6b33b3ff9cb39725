#pragma once
// A text log of one HID device's input reports, in the spirit of candump -L: a header that
// names the device and carries its report descriptor (so a replay can decode without the
// device), then one report per line with its time since the recording started.
//   # pd-hid-recording 1
//   # device 1209:0001 serial "PD0001" product "PD Phantom bridge"
//   # descriptor 0600FF0901A101...
//   (0.001000) 0107001000...
// Lines starting with '#' after the header are comments. Errors name the line.
#include <cstdint>
#include <expected>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace pd::fw::hid {

struct RecordedReport {
  int64_t time_us = 0;   // since the recording started
  std::vector<uint8_t> bytes;
  friend bool operator==(const RecordedReport&, const RecordedReport&) = default;
};

struct Recording {
  uint16_t vendor_id = 0, product_id = 0;
  std::string serial, product;
  std::vector<uint8_t> descriptor;
  std::vector<RecordedReport> reports;
};

constexpr int kRecordingVersion = 1;

std::string format_recording_header(const Recording& r);   // the three header lines, each ending in '\n'
std::string format_recorded_report(const RecordedReport& r);   // one line, no '\n'
std::expected<Recording, std::string> parse_recording(std::string_view text);

std::string to_hex(std::span<const uint8_t> bytes);
std::expected<std::vector<uint8_t>, std::string> from_hex(std::string_view hex);

}  // namespace pd::fw::hid
