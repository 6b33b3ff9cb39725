#include "firmware_iface/puck_protocol.h"

#include <algorithm>
#include <fmt/format.h>

namespace pd::fw::puck {
namespace {

std::string where(const CanFrame& f) { return fmt::format("puck frame 0x{:03X}", f.id); }

int32_t sign_extend(uint32_t v, int bits) {
  const uint32_t sign = 1u << (bits - 1);
  v &= (1u << bits) - 1;
  return static_cast<int32_t>(v ^ sign) - static_cast<int32_t>(sign);
}

}  // namespace

uint32_t encode_id(Address a) {
  return (a.group ? kGroupBit : 0u) | ((static_cast<uint32_t>(a.from) & 0x1F) << 5) |
         (static_cast<uint32_t>(a.to) & 0x1F);
}

std::expected<Address, std::string> decode_id(const CanFrame& f) {
  if (f.extended || f.error || f.id > 0x7FF)
    return std::unexpected(fmt::format("{}: not an 11-bit puck identifier", where(f)));
  if (f.remote) return std::unexpected(fmt::format("{}: remote frame, pucks send none", where(f)));
  return Address{static_cast<int>((f.id & kFromMask) >> 5), static_cast<int>(f.id & 0x1F),
                 (f.id & kGroupBit) != 0};
}

CanFrame encode_get(Address a, int property_id) {
  CanFrame f;
  f.id = encode_id(a);
  f.len = 1;
  f.data[0] = static_cast<uint8_t>(property_id & 0x7F);
  return f;
}

std::expected<int, std::string> decode_get(const CanFrame& f) {
  if (f.len != 1) return std::unexpected(fmt::format("{}: GET needs 1 byte, got {}", where(f), f.len));
  if (f.data[0] & 0x80) return std::unexpected(fmt::format("{}: GET has the SET bit", where(f)));
  return f.data[0] & 0x7F;
}

CanFrame encode_set(Address a, int property_id, int32_t value) {
  CanFrame f;
  f.id = encode_id(a);
  f.len = 6;
  const auto u = static_cast<uint32_t>(value);
  f.data = {static_cast<uint8_t>(0x80 | (property_id & 0x7F)), 0, static_cast<uint8_t>(u),
            static_cast<uint8_t>(u >> 8), static_cast<uint8_t>(u >> 16), static_cast<uint8_t>(u >> 24), 0,
            0};
  return f;
}

std::expected<PropertyValue, std::string> decode_set(const CanFrame& f) {
  if (f.len != 4 && f.len != 6)
    return std::unexpected(fmt::format("{}: SET/reply needs 4 or 6 bytes, got {}", where(f), f.len));
  if (!(f.data[0] & 0x80)) return std::unexpected(fmt::format("{}: SET/reply lacks the SET bit", where(f)));
  uint32_t u = f.data[2] | (static_cast<uint32_t>(f.data[3]) << 8);
  int32_t value = sign_extend(u, 16);
  if (f.len == 6) {
    u |= (static_cast<uint32_t>(f.data[4]) << 16) | (static_cast<uint32_t>(f.data[5]) << 24);
    value = static_cast<int32_t>(u);
  }
  return PropertyValue{f.data[0] & 0x7F, value};
}

std::expected<CanFrame, std::string> encode_position(Address a, int32_t counts) {
  if (counts < kPositionMin || counts > kPositionMax)
    return std::unexpected(fmt::format("position {} counts does not fit 22 bits", counts));
  CanFrame f;
  f.id = encode_id(a);
  f.len = 3;
  const auto u = static_cast<uint32_t>(counts) & 0x3FFFFF;
  f.data[0] = static_cast<uint8_t>(u >> 16);
  f.data[1] = static_cast<uint8_t>(u >> 8);
  f.data[2] = static_cast<uint8_t>(u);
  return f;
}

std::expected<int32_t, std::string> decode_position(const CanFrame& f) {
  if (f.len != 3 && f.len != 6)
    return std::unexpected(fmt::format("{}: position reply needs 3 or 6 bytes, got {}", where(f), f.len));
  if (f.data[0] & 0xC0)
    return std::unexpected(fmt::format("{}: position reply has the top bits of byte 0 set", where(f)));
  const uint32_t u = (static_cast<uint32_t>(f.data[0] & 0x3F) << 16) | (static_cast<uint32_t>(f.data[1]) << 8) |
                     f.data[2];
  return sign_extend(u, 22);
}

CanFrame encode_packed_torques(Address a, int torque_property_id, std::span<const int32_t, 4> torques) {
  std::array<uint32_t, 4> t{};
  for (size_t i = 0; i < 4; ++i)
    t[i] = static_cast<uint32_t>(std::clamp(torques[i], -kMaxPackedTorque, kMaxPackedTorque)) & 0x3FFF;
  // 56 bits after the property byte: t0 t1 t2 t3, 14 bits each, most significant first.
  const uint64_t bits = (uint64_t{t[0]} << 42) | (uint64_t{t[1]} << 28) | (uint64_t{t[2]} << 14) | t[3];
  CanFrame f;
  f.id = encode_id(a);
  f.len = 8;
  f.data[0] = static_cast<uint8_t>(0x80 | (torque_property_id & 0x7F));
  for (int i = 0; i < 7; ++i) f.data[1 + i] = static_cast<uint8_t>(bits >> (8 * (6 - i)));
  return f;
}

std::expected<PackedTorques, std::string> decode_packed_torques(const CanFrame& f) {
  if (f.len != 8)
    return std::unexpected(fmt::format("{}: packed torques need 8 bytes, got {}", where(f), f.len));
  if (!(f.data[0] & 0x80)) return std::unexpected(fmt::format("{}: packed torques lack the SET bit", where(f)));
  uint64_t bits = 0;
  for (int i = 0; i < 7; ++i) bits = (bits << 8) | f.data[1 + i];
  PackedTorques out;
  out.property_id = f.data[0] & 0x7F;
  for (int i = 0; i < 4; ++i) out.torques[i] = sign_extend(static_cast<uint32_t>(bits >> (14 * (3 - i))), 14);
  return out;
}

}  // namespace pd::fw::puck
