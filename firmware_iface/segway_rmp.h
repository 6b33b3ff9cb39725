#pragma once
// Segway RMP 50/100/200/400 CAN protocol (the RMP "CAN interface" family): message packing,
// encode and decode both ways, values in SI units named in each field. 500 kbit/s, 11-bit ids,
// every message 8 bytes: four 16-bit slots, each most significant byte first. A 32-bit value
// takes two slots, the low 16-bit word first (bytes 0-1 low word, 2-3 high word).
//
// The RMP sends 0x400-0x407 once per control cycle (100 Hz; 0x400 last, its arrival closes a
// cycle) and 0x680 (CU status); the host sends 0x413 (motion + one configuration command) and
// 0x412 (shut down). An RMP 400 is two RMP 200 powerbases, each on its own CAN bus, each
// speaking this protocol. Sources, and where they disagree: docs/segway-rmp.md.
#include <array>
#include <cstdint>
#include <expected>
#include <optional>
#include <string>
#include <string_view>
#include <variant>

#include "firmware_iface/can_frame.h"

namespace pd::fw::rmp {

constexpr uint32_t kBitRate = 500000;
constexpr uint8_t kFrameLen = 8;

constexpr uint32_t kHeaderId = 0x400;           // "message 1": firmware build id
constexpr uint32_t kAttitudeId = 0x401;         // pitch, pitch rate, roll, roll rate
constexpr uint32_t kWheelRatesId = 0x402;       // wheel velocities, yaw rate, frame counter
constexpr uint32_t kWheelTravelId = 0x403;      // integrated left/right wheel displacement
constexpr uint32_t kBodyTravelId = 0x404;       // integrated fore-aft displacement and yaw
constexpr uint32_t kTorquesId = 0x405;          // motor torques
constexpr uint32_t kPowerId = 0x406;            // operational mode, gain schedule, batteries
constexpr uint32_t kCommandEchoId = 0x407;      // the velocity and turn commands it is using
constexpr uint32_t kShutdownId = 0x412;         // host -> RMP: power down
constexpr uint32_t kCommandId = 0x413;          // host -> RMP: motion and configuration
constexpr uint32_t kCuStatusId = 0x680;         // CU status words (faults, motors enabled)

// Command limits (Segway's interface guide as quoted by Player, CARMEN and Orca).
constexpr int16_t kMaxVelocityCounts = 1176;
constexpr int16_t kMaxTurnCounts = 1024;

enum class RmpModel : uint8_t { Rmp50, Rmp100, Rmp200, Rmp400 };

// Counts per unit on the wire. One table (segway_rmp.cpp), one row per model.
struct ScaleFactors {
  double counts_per_m;            // 0x403 wheel and 0x404 fore-aft displacement
  double counts_per_m_per_s;      // 0x402 wheel velocities, 0x413/0x407 velocity command
  double counts_per_deg;          // 0x401 pitch and roll
  double counts_per_deg_per_s;    // 0x401 pitch/roll rates, 0x402 yaw rate, 0x413/0x407 turn
  double counts_per_rev;          // 0x404 integrated yaw (one revolution of the base)
  double counts_per_nm;           // 0x405 motor torque
  double ui_battery_offset_v;     // 0x406 UI battery: V = offset + counts * per_count
  double ui_battery_v_per_count;
  double base_battery_counts_per_v;   // 0x406 powerbase (CU) battery: V = counts / this
  double seconds_per_frame;       // 0x402 frame counter period
};

const ScaleFactors& scale_factors(RmpModel m);
const char* model_name(RmpModel m);   // "rmp50", "rmp100", "rmp200", "rmp400"
std::optional<RmpModel> model_from_name(std::string_view name);

enum class OperationalMode : uint16_t { Disabled = 0, Tractor = 1, Balance = 2, PowerDown = 3 };
enum class GainSchedule : uint16_t { Light = 0, Tall = 1, Heavy = 2 };
const char* mode_name(OperationalMode m);
const char* gain_name(GainSchedule g);

// 0x413's configuration command (slot 2) and its argument (slot 3), both unsigned 16-bit.
enum class ConfigCommand : uint16_t {
  None = 0,                  // argument ignored
  MaxVelocityScale = 10,     // argument 0..16: the velocity limit is arg/16 of the maximum
  MaxAccelerationScale = 11, // argument 0..16: arg/16 of the maximum acceleration
  MaxTurnScale = 12,         // argument 0..16: arg/16 of the maximum turn rate
  GainSchedule = 13,         // argument a GainSchedule: 0 light, 1 tall, 2 heavy
  CurrentLimitScale = 14,    // argument 0..256: arg/256 of the maximum motor current
  BalanceLockout = 15,       // argument 0 balance allowed, 1 balance locked out
  OperationalMode = 16,      // argument an OperationalMode: 1 tractor, 2 balance, 3 power down
  ResetIntegrators = 50,     // argument a mask of kReset* bits
};
constexpr uint16_t kResetRightWheel = 0x01;
constexpr uint16_t kResetLeftWheel = 0x02;
constexpr uint16_t kResetYaw = 0x04;
constexpr uint16_t kResetForeAft = 0x08;
constexpr uint16_t kResetAll = 0x0F;

const char* config_name(ConfigCommand c);
std::optional<ConfigCommand> config_from_id(uint16_t id);
// The largest argument `c` takes (0 for None: any argument is ignored, and kept as sent).
uint16_t config_arg_max(ConfigCommand c);
// An argument for the three x/16 scales and the x/256 current limit from a fraction 0..1,
// rounded down as libsegwayrmp does; fractions outside [0, 1] are clamped.
uint16_t scale_arg(ConfigCommand c, double fraction);

// ---- Status messages, RMP -> host ----

struct RmpHeader {            // 0x400
  uint16_t build_id = 0;      // slot 0: CU firmware build id (Orca); slots 1-3 undocumented
  std::array<uint16_t, 3> reserved{};
};
struct RmpAttitude {          // 0x401, all signed 16-bit
  double pitch_deg = 0;
  double pitch_rate_deg_s = 0;
  double roll_deg = 0;
  double roll_rate_deg_s = 0;
};
struct RmpWheelRates {        // 0x402: signed 16-bit velocities and rate, unsigned 16-bit counter
  double left_m_s = 0;
  double right_m_s = 0;
  double yaw_rate_deg_s = 0;  // the sign the RMP reports (Player: clockwise positive)
  uint16_t frame_counter = 0; // +1 each control frame (seconds_per_frame), wraps at 65536
};
struct RmpWheelTravel {       // 0x403, signed 32-bit each
  double left_m = 0;
  double right_m = 0;
};
struct RmpBodyTravel {        // 0x404, signed 32-bit each
  double fore_aft_m = 0;
  double yaw_deg = 0;         // integrated yaw, counts_per_rev per 360 deg
};
struct RmpTorques {           // 0x405: signed 16-bit torques; slots 2-3 undocumented
  double left_nm = 0;
  double right_nm = 0;
  std::array<uint16_t, 2> reserved{};
};
struct RmpPower {             // 0x406, all unsigned 16-bit
  OperationalMode mode = OperationalMode::Disabled;
  GainSchedule gain = GainSchedule::Light;
  double ui_battery_v = 0;
  double base_battery_v = 0;
};
struct RmpCommandEcho {       // 0x407: signed 16-bit; slots 2-3 undocumented
  double velocity_m_s = 0;
  double yaw_rate_deg_s = 0;
  std::array<uint16_t, 2> reserved{};
};
struct RmpCuStatus {          // 0x680, unsigned 16-bit slots
  uint16_t mode_and_wake = 0; // slot 0: controller mode and wake control
  uint16_t word1 = 0;         // kWord1* flags
  uint16_t word2 = 0;         // kWord2* flags (side A low byte, side B high byte)
  uint16_t reserved = 0;
};
constexpr uint16_t kWord1MotorsEnabled = 0x0080;
constexpr uint16_t kWord1BalanceMode = 0x0100;
constexpr uint16_t kWord2EStopOpenA = 0x0002;
constexpr uint16_t kWord2EStopOpenB = 0x0200;
// The names of the flags set in a status word, "; "-separated, empty when none.
std::string word1_flags(uint16_t word1);
std::string word2_flags(uint16_t word2);

using RmpStatusMessage = std::variant<RmpHeader, RmpAttitude, RmpWheelRates, RmpWheelTravel, RmpBodyTravel,
                                      RmpTorques, RmpPower, RmpCommandEcho, RmpCuStatus>;

// A frame from the RMP, decoded: fails, naming what was wrong, for other ids, extended, remote
// and error frames, lengths other than 8, and values no RMP sends (|pitch| or |roll| over
// 180 deg, a mode or gain schedule that does not exist, an echoed command past its limits).
std::expected<RmpStatusMessage, std::string> decode_status(const CanFrame& f, RmpModel model);
// Each value rounded to the nearest count; fails when one does not fit its field.
std::expected<CanFrame, std::string> encode_status(const RmpStatusMessage& m, RmpModel model);

// One control cycle's worth of status, as the driver keeps it: each message fills its part.
struct RmpStatus {
  RmpHeader header;
  RmpAttitude attitude;
  RmpWheelRates rates;
  RmpWheelTravel wheels;
  RmpBodyTravel body;
  RmpTorques torques;
  RmpPower power;
  RmpCommandEcho command;
  RmpCuStatus cu;
  uint16_t seen = 0;   // bit (id & 0xF) for 0x400-0x407, bit 8 for 0x680
  // Whether 0x401-0x407 have all arrived since the last clear.
  bool complete() const { return (seen & 0xFE) == 0xFE; }
};
void record(RmpStatus& s, const RmpStatusMessage& m);

// ---- Commands, host -> RMP ----

struct RmpCommand {           // 0x413
  double velocity_m_s = 0;    // slot 0, signed, |counts| <= kMaxVelocityCounts
  double yaw_rate_deg_s = 0;  // slot 1, signed, |counts| <= kMaxTurnCounts
  ConfigCommand config = ConfigCommand::None;   // slot 2
  uint16_t config_arg = 0;                      // slot 3
};
// Fails (never clamps) when the velocity or turn is past the RMP's limits for `model`, or the
// argument past config_arg_max.
std::expected<CanFrame, std::string> encode_command(const RmpCommand& c, RmpModel model);
std::expected<RmpCommand, std::string> decode_command(const CanFrame& f, RmpModel model);
// The raw counts of slots 0 and 1, for tools that show them.
std::expected<std::array<int16_t, 2>, std::string> command_counts(const CanFrame& f);

// 0x412: the RMP powers down on the id alone; we send 8 zero bytes. Any payload is accepted
// on decode (CARMEN sends 8 uninitialised bytes, a UI was logged sending its battery there).
CanFrame encode_shutdown();
std::expected<void, std::string> decode_shutdown(const CanFrame& f);

}  // namespace pd::fw::rmp
