#include "firmware_iface/segway_rmp.h"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>

namespace pd::fw::rmp {
namespace {

// Counts per unit, from Segway's RMP interface guide as quoted by libsegwayrmp
// (SetConstantsBySegwayType_), Orca's rmpdefs.h and Player's segwayrmp driver (RMP 200 only);
// CARMEN's segwaycore.c agrees for the RMP 200. docs/segway-rmp.md says where they differ.
constexpr ScaleFactors kRmp50_100{40181.0, 401.0, 7.8, 7.8, 117031.0, 1463.0, 1.4, 0.0125, 4.0, 0.01};
constexpr ScaleFactors kRmp200_400{33215.0, 332.0, 7.8, 7.8, 112644.0, 1094.0, 1.4, 0.0125, 4.0, 0.01};

constexpr double kMaxAngleDeg = 180.0;

std::string where(const CanFrame& f) { return fmt::format("RMP frame 0x{:03X}", f.id); }

uint16_t slot(const CanFrame& f, int i) {
  return static_cast<uint16_t>((f.data[2 * i] << 8) | f.data[2 * i + 1]);
}
int16_t sslot(const CanFrame& f, int i) { return static_cast<int16_t>(slot(f, i)); }
// Two slots, the low word first.
int32_t sword(const CanFrame& f, int i) {
  return static_cast<int32_t>(static_cast<uint32_t>(slot(f, i)) | (static_cast<uint32_t>(slot(f, i + 1)) << 16));
}

void put(CanFrame& f, int i, uint16_t v) {
  f.data[2 * i] = static_cast<uint8_t>(v >> 8);
  f.data[2 * i + 1] = static_cast<uint8_t>(v);
}
void put32(CanFrame& f, int i, int32_t v) {
  const auto u = static_cast<uint32_t>(v);
  put(f, i, static_cast<uint16_t>(u));
  put(f, i + 1, static_cast<uint16_t>(u >> 16));
}

CanFrame frame(uint32_t id) {
  CanFrame f;
  f.id = id;
  f.len = kFrameLen;
  return f;
}

// Rounds value*scale to the nearest count; fails when it does not fit [lo, hi].
std::expected<int64_t, std::string> counts(const char* what, double value, double scale, int64_t lo, int64_t hi) {
  const double c = std::round(value * scale);
  if (!std::isfinite(c) || c < static_cast<double>(lo) || c > static_cast<double>(hi))
    return std::unexpected(fmt::format("{} {} is {} counts, outside [{}, {}]", what, value, c, lo, hi));
  return static_cast<int64_t>(c);
}

// Small helpers so that encode_status reads as a table.
struct Packer {
  CanFrame f;
  std::string error;
  void s16(int i, const char* what, double v, double scale, int64_t lim = 32767) {
    if (!error.empty()) return;
    auto c = counts(what, v, scale, lim == 32767 ? -32768 : -lim, lim);
    if (!c) error = c.error();
    else put(f, i, static_cast<uint16_t>(static_cast<int16_t>(*c)));
  }
  void u16(int i, const char* what, double v, double scale, double offset = 0) {
    if (!error.empty()) return;
    auto c = counts(what, v - offset, scale, 0, 65535);
    if (!c) error = c.error();
    else put(f, i, static_cast<uint16_t>(*c));
  }
  void s32(int i, const char* what, double v, double scale) {
    if (!error.empty()) return;
    auto c = counts(what, v, scale, INT32_MIN, INT32_MAX);
    if (!c) error = c.error();
    else put32(f, i, static_cast<int32_t>(*c));
  }
  std::expected<CanFrame, std::string> done() {
    if (!error.empty()) return std::unexpected(fmt::format("RMP 0x{:03X}: {}", f.id, error));
    return f;
  }
};

std::expected<void, std::string> check_frame(const CanFrame& f) {
  if (f.error) return std::unexpected(fmt::format("{}: an error frame, no RMP message", where(f)));
  if (f.extended) return std::unexpected(fmt::format("{}: extended (29-bit) id, the RMP uses 11-bit ids", where(f)));
  if (f.remote) return std::unexpected(fmt::format("{}: remote frame, the RMP sends none", where(f)));
  if (f.len != kFrameLen)
    return std::unexpected(fmt::format("{}: RMP messages are 8 bytes, got {}", where(f), f.len));
  return {};
}

std::expected<double, std::string> angle(const CanFrame& f, int i, const char* what, double per_deg) {
  const double deg = sslot(f, i) / per_deg;
  if (std::abs(deg) > kMaxAngleDeg)
    return std::unexpected(fmt::format("{}: {} {} counts ({:.1f} deg) out of range (+-180 deg)", where(f), what,
                                       sslot(f, i), deg));
  return deg;
}

std::expected<void, std::string> check_turn_and_velocity(const CanFrame& f, const char* what) {
  const int16_t v = sslot(f, 0), t = sslot(f, 1);
  if (v > kMaxVelocityCounts || v < -kMaxVelocityCounts)
    return std::unexpected(fmt::format("{}: {} velocity {} counts out of range (+-{})", where(f), what, v,
                                       kMaxVelocityCounts));
  if (t > kMaxTurnCounts || t < -kMaxTurnCounts)
    return std::unexpected(
        fmt::format("{}: {} turn {} counts out of range (+-{})", where(f), what, t, kMaxTurnCounts));
  return {};
}

}  // namespace

const ScaleFactors& scale_factors(RmpModel m) {
  switch (m) {
    case RmpModel::Rmp50:
    case RmpModel::Rmp100: return kRmp50_100;
    case RmpModel::Rmp200:
    case RmpModel::Rmp400: return kRmp200_400;
  }
  return kRmp200_400;
}

const char* model_name(RmpModel m) {
  switch (m) {
    case RmpModel::Rmp50: return "rmp50";
    case RmpModel::Rmp100: return "rmp100";
    case RmpModel::Rmp200: return "rmp200";
    case RmpModel::Rmp400: return "rmp400";
  }
  return "?";
}

std::optional<RmpModel> model_from_name(std::string_view name) {
  for (RmpModel m : {RmpModel::Rmp50, RmpModel::Rmp100, RmpModel::Rmp200, RmpModel::Rmp400})
    if (name == model_name(m)) return m;
  return std::nullopt;
}

const char* mode_name(OperationalMode m) {
  switch (m) {
    case OperationalMode::Disabled: return "disabled";
    case OperationalMode::Tractor: return "tractor";
    case OperationalMode::Balance: return "balance";
    case OperationalMode::PowerDown: return "power down";
  }
  return "?";
}

const char* gain_name(GainSchedule g) {
  switch (g) {
    case GainSchedule::Light: return "light";
    case GainSchedule::Tall: return "tall";
    case GainSchedule::Heavy: return "heavy";
  }
  return "?";
}

const char* config_name(ConfigCommand c) {
  switch (c) {
    case ConfigCommand::None: return "none";
    case ConfigCommand::MaxVelocityScale: return "max velocity scale";
    case ConfigCommand::MaxAccelerationScale: return "max acceleration scale";
    case ConfigCommand::MaxTurnScale: return "max turn scale";
    case ConfigCommand::GainSchedule: return "gain schedule";
    case ConfigCommand::CurrentLimitScale: return "current limit scale";
    case ConfigCommand::BalanceLockout: return "balance lockout";
    case ConfigCommand::OperationalMode: return "operational mode";
    case ConfigCommand::ResetIntegrators: return "reset integrators";
  }
  return "?";
}

std::optional<ConfigCommand> config_from_id(uint16_t id) {
  switch (id) {
    case 0: case 10: case 11: case 12: case 13: case 14: case 15: case 16: case 50:
      return static_cast<ConfigCommand>(id);
    default: return std::nullopt;
  }
}

uint16_t config_arg_max(ConfigCommand c) {
  switch (c) {
    case ConfigCommand::None: return 0xFFFF;
    case ConfigCommand::MaxVelocityScale:
    case ConfigCommand::MaxAccelerationScale:
    case ConfigCommand::MaxTurnScale: return 16;
    case ConfigCommand::GainSchedule: return 2;
    case ConfigCommand::CurrentLimitScale: return 256;
    case ConfigCommand::BalanceLockout: return 1;
    case ConfigCommand::OperationalMode: return 3;
    case ConfigCommand::ResetIntegrators: return kResetAll;
  }
  return 0;
}

uint16_t scale_arg(ConfigCommand c, double fraction) {
  const double full = c == ConfigCommand::CurrentLimitScale ? 256.0 : 16.0;
  return static_cast<uint16_t>(std::floor(std::clamp(fraction, 0.0, 1.0) * full));
}

std::string word1_flags(uint16_t w) {
  static constexpr std::pair<uint16_t, const char*> kFlags[] = {
      {0x0001, "safety shutdown 1"}, {0x0004, "safety shutdown 2"},   {0x0008, "disable response"},
      {0x0010, "speed limit 4 mph"}, {0x0020, "speed limit 0 mph"},   {0x0040, "system integrity fault"},
      {0x0080, "motors enabled"},    {0x0100, "balance mode"},        {0x0200, "yaw transient"},
      {0x0400, "empty battery"},     {0x1000, "wheel slip"},          {0x2000, "motor feedback fault"},
      {0x4000, "low battery"}};
  std::string out;
  for (auto [bit, name] : kFlags)
    if (w & bit) out += (out.empty() ? "" : "; ") + std::string(name);
  return out;
}

std::string word2_flags(uint16_t w) {
  static constexpr const char* kFlags[] = {"pitch limit",   "e-stop open",       "position error limit",
                                           "max velocity",  "battery empty",     "battery temperature",
                                           "roll limit",    "low bus voltage"};
  std::string out;
  for (int side = 0; side < 2; ++side)
    for (int b = 0; b < 8; ++b)
      if (w & (1u << (8 * side + b)))
        out += (out.empty() ? "" : "; ") + fmt::format("{} ({})", kFlags[b], side == 0 ? 'A' : 'B');
  return out;
}

std::expected<RmpStatusMessage, std::string> decode_status(const CanFrame& f, RmpModel model) {
  if (auto ok = check_frame(f); !ok) return std::unexpected(ok.error());
  const ScaleFactors& s = scale_factors(model);
  switch (f.id) {
    case kHeaderId: return RmpHeader{slot(f, 0), {slot(f, 1), slot(f, 2), slot(f, 3)}};
    case kAttitudeId: {
      auto pitch = angle(f, 0, "pitch", s.counts_per_deg);
      if (!pitch) return std::unexpected(pitch.error());
      auto roll = angle(f, 2, "roll", s.counts_per_deg);
      if (!roll) return std::unexpected(roll.error());
      return RmpAttitude{*pitch, sslot(f, 1) / s.counts_per_deg_per_s, *roll, sslot(f, 3) / s.counts_per_deg_per_s};
    }
    case kWheelRatesId:
      return RmpWheelRates{sslot(f, 0) / s.counts_per_m_per_s, sslot(f, 1) / s.counts_per_m_per_s,
                           sslot(f, 2) / s.counts_per_deg_per_s, slot(f, 3)};
    case kWheelTravelId: return RmpWheelTravel{sword(f, 0) / s.counts_per_m, sword(f, 2) / s.counts_per_m};
    case kBodyTravelId: return RmpBodyTravel{sword(f, 0) / s.counts_per_m, sword(f, 2) / s.counts_per_rev * 360.0};
    case kTorquesId:
      return RmpTorques{sslot(f, 0) / s.counts_per_nm, sslot(f, 1) / s.counts_per_nm, {slot(f, 2), slot(f, 3)}};
    case kPowerId: {
      const uint16_t mode = slot(f, 0), gain = slot(f, 1);
      if (mode > 3)
        return std::unexpected(fmt::format("{}: operational mode {} out of range (0-3)", where(f), mode));
      if (gain > 2) return std::unexpected(fmt::format("{}: gain schedule {} out of range (0-2)", where(f), gain));
      return RmpPower{static_cast<OperationalMode>(mode), static_cast<GainSchedule>(gain),
                      s.ui_battery_offset_v + slot(f, 2) * s.ui_battery_v_per_count,
                      slot(f, 3) / s.base_battery_counts_per_v};
    }
    case kCommandEchoId: {
      if (auto ok = check_turn_and_velocity(f, "echoed"); !ok) return std::unexpected(ok.error());
      return RmpCommandEcho{sslot(f, 0) / s.counts_per_m_per_s, sslot(f, 1) / s.counts_per_deg_per_s,
                            {slot(f, 2), slot(f, 3)}};
    }
    case kCuStatusId: return RmpCuStatus{slot(f, 0), slot(f, 1), slot(f, 2), slot(f, 3)};
    default:
      return std::unexpected(
          fmt::format("{}: not an RMP status id (0x400-0x407, 0x680)", where(f)));
  }
}

std::expected<CanFrame, std::string> encode_status(const RmpStatusMessage& m, RmpModel model) {
  const ScaleFactors& s = scale_factors(model);
  const int64_t angle_lim = static_cast<int64_t>(std::floor(kMaxAngleDeg * s.counts_per_deg));
  return std::visit(
      [&](const auto& v) -> std::expected<CanFrame, std::string> {
        using T = std::decay_t<decltype(v)>;
        Packer p;
        if constexpr (std::is_same_v<T, RmpHeader>) {
          p.f = frame(kHeaderId);
          put(p.f, 0, v.build_id);
          for (int i = 0; i < 3; ++i) put(p.f, i + 1, v.reserved[i]);
        } else if constexpr (std::is_same_v<T, RmpAttitude>) {
          p.f = frame(kAttitudeId);
          p.s16(0, "pitch", v.pitch_deg, s.counts_per_deg, angle_lim);
          p.s16(1, "pitch rate", v.pitch_rate_deg_s, s.counts_per_deg_per_s);
          p.s16(2, "roll", v.roll_deg, s.counts_per_deg, angle_lim);
          p.s16(3, "roll rate", v.roll_rate_deg_s, s.counts_per_deg_per_s);
        } else if constexpr (std::is_same_v<T, RmpWheelRates>) {
          p.f = frame(kWheelRatesId);
          p.s16(0, "left wheel velocity", v.left_m_s, s.counts_per_m_per_s);
          p.s16(1, "right wheel velocity", v.right_m_s, s.counts_per_m_per_s);
          p.s16(2, "yaw rate", v.yaw_rate_deg_s, s.counts_per_deg_per_s);
          put(p.f, 3, v.frame_counter);
        } else if constexpr (std::is_same_v<T, RmpWheelTravel>) {
          p.f = frame(kWheelTravelId);
          p.s32(0, "left wheel displacement", v.left_m, s.counts_per_m);
          p.s32(2, "right wheel displacement", v.right_m, s.counts_per_m);
        } else if constexpr (std::is_same_v<T, RmpBodyTravel>) {
          p.f = frame(kBodyTravelId);
          p.s32(0, "fore-aft displacement", v.fore_aft_m, s.counts_per_m);
          p.s32(2, "yaw displacement", v.yaw_deg, s.counts_per_rev / 360.0);
        } else if constexpr (std::is_same_v<T, RmpTorques>) {
          p.f = frame(kTorquesId);
          p.s16(0, "left motor torque", v.left_nm, s.counts_per_nm);
          p.s16(1, "right motor torque", v.right_nm, s.counts_per_nm);
          put(p.f, 2, v.reserved[0]);
          put(p.f, 3, v.reserved[1]);
        } else if constexpr (std::is_same_v<T, RmpPower>) {
          p.f = frame(kPowerId);
          put(p.f, 0, static_cast<uint16_t>(v.mode));
          put(p.f, 1, static_cast<uint16_t>(v.gain));
          p.u16(2, "UI battery", v.ui_battery_v, 1.0 / s.ui_battery_v_per_count, s.ui_battery_offset_v);
          p.u16(3, "base battery", v.base_battery_v, s.base_battery_counts_per_v);
        } else if constexpr (std::is_same_v<T, RmpCommandEcho>) {
          p.f = frame(kCommandEchoId);
          p.s16(0, "echoed velocity", v.velocity_m_s, s.counts_per_m_per_s, kMaxVelocityCounts);
          p.s16(1, "echoed turn", v.yaw_rate_deg_s, s.counts_per_deg_per_s, kMaxTurnCounts);
          put(p.f, 2, v.reserved[0]);
          put(p.f, 3, v.reserved[1]);
        } else if constexpr (std::is_same_v<T, RmpCuStatus>) {
          p.f = frame(kCuStatusId);
          put(p.f, 0, v.mode_and_wake);
          put(p.f, 1, v.word1);
          put(p.f, 2, v.word2);
          put(p.f, 3, v.reserved);
        }
        return p.done();
      },
      m);
}

void record(RmpStatus& s, const RmpStatusMessage& m) {
  std::visit(
      [&](const auto& v) {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, RmpHeader>) s.header = v, s.seen |= 1u << 0;
        else if constexpr (std::is_same_v<T, RmpAttitude>) s.attitude = v, s.seen |= 1u << 1;
        else if constexpr (std::is_same_v<T, RmpWheelRates>) s.rates = v, s.seen |= 1u << 2;
        else if constexpr (std::is_same_v<T, RmpWheelTravel>) s.wheels = v, s.seen |= 1u << 3;
        else if constexpr (std::is_same_v<T, RmpBodyTravel>) s.body = v, s.seen |= 1u << 4;
        else if constexpr (std::is_same_v<T, RmpTorques>) s.torques = v, s.seen |= 1u << 5;
        else if constexpr (std::is_same_v<T, RmpPower>) s.power = v, s.seen |= 1u << 6;
        else if constexpr (std::is_same_v<T, RmpCommandEcho>) s.command = v, s.seen |= 1u << 7;
        else if constexpr (std::is_same_v<T, RmpCuStatus>) s.cu = v, s.seen |= 1u << 8;
      },
      m);
}

std::expected<CanFrame, std::string> encode_command(const RmpCommand& c, RmpModel model) {
  const ScaleFactors& s = scale_factors(model);
  if (c.config != ConfigCommand::None && c.config_arg > config_arg_max(c.config))
    return std::unexpected(fmt::format("RMP 0x413: {} argument {} out of range (0-{})", config_name(c.config),
                                       c.config_arg, config_arg_max(c.config)));
  Packer p;
  p.f = frame(kCommandId);
  p.s16(0, "velocity", c.velocity_m_s, s.counts_per_m_per_s, kMaxVelocityCounts);
  p.s16(1, "turn", c.yaw_rate_deg_s, s.counts_per_deg_per_s, kMaxTurnCounts);
  put(p.f, 2, static_cast<uint16_t>(c.config));
  put(p.f, 3, c.config_arg);
  return p.done();
}

std::expected<std::array<int16_t, 2>, std::string> command_counts(const CanFrame& f) {
  if (auto ok = check_frame(f); !ok) return std::unexpected(ok.error());
  if (f.id != kCommandId) return std::unexpected(fmt::format("{}: not the RMP command id 0x413", where(f)));
  return std::array<int16_t, 2>{sslot(f, 0), sslot(f, 1)};
}

std::expected<RmpCommand, std::string> decode_command(const CanFrame& f, RmpModel model) {
  if (auto ok = check_frame(f); !ok) return std::unexpected(ok.error());
  if (f.id != kCommandId) return std::unexpected(fmt::format("{}: not the RMP command id 0x413", where(f)));
  if (auto ok = check_turn_and_velocity(f, "commanded"); !ok) return std::unexpected(ok.error());
  auto config = config_from_id(slot(f, 2));
  if (!config)
    return std::unexpected(fmt::format("{}: configuration command {} unknown (0, 10-16, 50)", where(f), slot(f, 2)));
  const uint16_t arg = slot(f, 3);
  if (*config != ConfigCommand::None && arg > config_arg_max(*config))
    return std::unexpected(fmt::format("{}: {} argument {} out of range (0-{})", where(f), config_name(*config), arg,
                                       config_arg_max(*config)));
  const ScaleFactors& s = scale_factors(model);
  return RmpCommand{sslot(f, 0) / s.counts_per_m_per_s, sslot(f, 1) / s.counts_per_deg_per_s, *config, arg};
}

CanFrame encode_shutdown() { return frame(kShutdownId); }

std::expected<void, std::string> decode_shutdown(const CanFrame& f) {
  if (f.error) return std::unexpected(fmt::format("{}: an error frame, no RMP message", where(f)));
  if (f.extended) return std::unexpected(fmt::format("{}: extended (29-bit) id, the RMP uses 11-bit ids", where(f)));
  if (f.remote) return std::unexpected(fmt::format("{}: remote frame, the RMP sends none", where(f)));
  if (f.id != kShutdownId) return std::unexpected(fmt::format("{}: not the RMP shutdown id 0x412", where(f)));
  return {};
}

}  // namespace pd::fw::rmp
