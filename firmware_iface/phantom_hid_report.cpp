#include "firmware_iface/phantom_hid_report.h"

#include <algorithm>

#include <fmt/format.h>

#include "firmware_iface/hid_descriptor.h"

namespace pd::fw::phantom {
namespace {

void put_u16(uint8_t* p, uint16_t v) {
  p[0] = static_cast<uint8_t>(v);
  p[1] = static_cast<uint8_t>(v >> 8);
}
void put_u32(uint8_t* p, uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<uint8_t>(v >> (8 * i));
}
uint16_t get_u16(const uint8_t* p) { return static_cast<uint16_t>(p[0] | (p[1] << 8)); }
uint32_t get_u32(const uint8_t* p) {
  return p[0] | (uint32_t{p[1]} << 8) | (uint32_t{p[2]} << 16) | (uint32_t{p[3]} << 24);
}

std::vector<uint8_t> make_descriptor() {
  using namespace hid;
  DescriptorWriter w;
  w.usage_page(kUsagePage).usage(kUsageBridge).collection(CollectionType::application);
  w.report_id(kInputReportId);
  w.usage(kUsageSequence).logical_min(0).logical_max(0xFFFF).report_size(16).report_count(1).input(flag::kDataVarAbs);
  w.usage_min(kUsageStatusFirst).usage_max(kUsageStatusFirst + kStatusBits - 1);
  w.logical_min(0).logical_max(1).report_size(1).report_count(kStatusBits).input(flag::kDataVarAbs);
  w.report_count(8 - kStatusBits).input(flag::kConstPadding);
  w.usage_page(page::kButton).usage_min(1).usage_max(kButtonCount);
  w.report_count(kButtonCount).input(flag::kDataVarAbs);
  w.report_count(8 - kButtonCount).input(flag::kConstPadding);
  w.usage_page(kUsagePage).usage_min(kUsageEncoderFirst).usage_max(kUsageEncoderFirst + kJointCount - 1);
  w.logical_min(INT32_MIN).logical_max(INT32_MAX).report_size(32).report_count(kJointCount).input(flag::kDataVarAbs);
  w.report_id(kOutputReportId);
  // Force in mN: the SI-linear force unit is the dyne (g cm s^-2); 1 mN = 10^2 dyn.
  w.push().unit(unit::kNewtonInSiLinear).unit_exponent(2);
  w.usage_min(kUsageForceFirst).usage_max(kUsageForceFirst + 2);
  w.logical_min(-kMaxForceMilliNewton).logical_max(kMaxForceMilliNewton).report_size(16).report_count(3);
  w.output(flag::kDataVarAbs).pop();
  w.usage(kUsageMotorsEnable).logical_min(0).logical_max(1).report_size(1).report_count(1).output(flag::kDataVarAbs);
  w.report_count(7).output(flag::kConstPadding);
  w.end_collection();
  return w.bytes();
}

}  // namespace

std::string usage_name(uint16_t id) {
  static constexpr std::array<const char*, kStatusBits> kStatus = {"status.homed", "status.motors_enabled",
                                                                  "status.overheat", "status.encoder_fault"};
  if (id == kUsageBridge) return "bridge";
  if (id == kUsageSequence) return "sequence";
  if (id >= kUsageStatusFirst && id < kUsageStatusFirst + kStatusBits) return kStatus[id - kUsageStatusFirst];
  if (id >= kUsageEncoderFirst && id < kUsageEncoderFirst + kJointCount)
    return fmt::format("encoder{}", id - kUsageEncoderFirst + 1);
  if (id >= kUsageForceFirst && id < kUsageForceFirst + 3) return fmt::format("force{}", id - kUsageForceFirst + 1);
  if (id == kUsageMotorsEnable) return "motors_enable";
  return {};
}

const std::vector<uint8_t>& report_descriptor() {
  static const std::vector<uint8_t> d = make_descriptor();
  return d;
}

std::array<uint8_t, kInputReportSize> encode_input(const InputReport& r) {
  std::array<uint8_t, kInputReportSize> b{};
  b[0] = kInputReportId;
  put_u16(&b[1], r.sequence);
  b[3] = r.status;
  b[4] = r.buttons;
  for (int j = 0; j < kJointCount; ++j) put_u32(&b[5 + 4 * j], static_cast<uint32_t>(r.counts[j]));
  return b;
}

std::expected<InputReport, std::string> decode_input(std::span<const uint8_t> bytes) {
  if (bytes.empty()) return std::unexpected(std::string("phantom input report: empty"));
  if (bytes[0] != kInputReportId)
    return std::unexpected(fmt::format("phantom input report: byte 0: report id 0x{:02X}, expected 0x{:02X}",
                                       bytes[0], kInputReportId));
  if (bytes.size() != kInputReportSize)
    return std::unexpected(fmt::format("phantom input report: {} bytes, expected {}", bytes.size(),
                                       kInputReportSize));
  InputReport r;
  r.sequence = get_u16(&bytes[1]);
  r.status = bytes[3];
  r.buttons = bytes[4];
  if (r.buttons & ~(kButton1 | kButton2 | kInkwell))
    return std::unexpected(fmt::format("phantom input report: byte 4: undefined button bits 0x{:02X}", r.buttons));
  for (int j = 0; j < kJointCount; ++j) r.counts[j] = static_cast<int32_t>(get_u32(&bytes[5 + 4 * j]));
  return r;
}

std::array<uint8_t, kOutputReportSize> encode_output(const OutputReport& r) {
  std::array<uint8_t, kOutputReportSize> b{};
  b[0] = kOutputReportId;
  for (int i = 0; i < 3; ++i) {
    const int v = std::clamp<int>(r.force_milli[i], -kMaxForceMilliNewton, kMaxForceMilliNewton);
    put_u16(&b[1 + 2 * i], static_cast<uint16_t>(static_cast<int16_t>(v)));
  }
  b[7] = r.motors_enabled ? 0x01 : 0x00;
  return b;
}

std::expected<OutputReport, std::string> decode_output(std::span<const uint8_t> bytes) {
  if (bytes.size() != kOutputReportSize)
    return std::unexpected(fmt::format("phantom output report: {} bytes, expected {}", bytes.size(),
                                       kOutputReportSize));
  if (bytes[0] != kOutputReportId)
    return std::unexpected(fmt::format("phantom output report: byte 0: report id 0x{:02X}, expected 0x{:02X}",
                                       bytes[0], kOutputReportId));
  OutputReport r;
  for (int i = 0; i < 3; ++i) {
    const auto v = static_cast<int16_t>(get_u16(&bytes[1 + 2 * i]));
    if (v < -kMaxForceMilliNewton || v > kMaxForceMilliNewton)
      return std::unexpected(
          fmt::format("phantom output report: bytes {}-{}: force {} mN beyond the +-{} mN limit", 1 + 2 * i,
                      2 + 2 * i, v, kMaxForceMilliNewton));
    r.force_milli[i] = v;
  }
  if (bytes[7] & ~0x01)
    return std::unexpected(fmt::format("phantom output report: byte 7: undefined flag bits 0x{:02X}", bytes[7]));
  r.motors_enabled = bytes[7] & 0x01;
  return r;
}

}  // namespace pd::fw::phantom
