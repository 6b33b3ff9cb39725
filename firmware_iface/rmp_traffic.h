#pragma once
// What a CAN frame on the Segway RMP's bus means, decoded without context but the model (whose
// scale factors turn counts into SI units): which message, which values, each named with its
// unit. Shared by every tool that shows the base's traffic (pd-diag base decode).
#include <array>
#include <cstdint>
#include <expected>
#include <string>

#include "firmware_iface/can_frame.h"
#include "firmware_iface/segway_rmp.h"

namespace pd::fw::rmp {

enum class MessageKind {
  Header, Attitude, WheelRates, WheelTravel, BodyTravel, Torques, Power, CommandEcho, CuStatus, Command, Shutdown
};
const char* kind_name(MessageKind k);   // "header", "attitude", ..., "command", "shutdown"

struct RmpMessage {
  uint32_t id = 0;
  RmpModel model = RmpModel::Rmp200;
  MessageKind kind = MessageKind::Header;
  RmpStatusMessage status;               // the status kinds
  RmpCommand command;                    // Command
  std::array<int16_t, 2> command_counts{};   // Command: velocity and turn as sent
};

// Fails, saying why, for frames that are no RMP message (other ids, extended, error or remote
// frames, lengths other than 8, values out of range).
std::expected<RmpMessage, std::string> describe(const CanFrame& f, RmpModel model);

// One line for people: "RMP -> host: attitude: pitch 0.897 deg, pitch rate 0.256 deg/s, ...".
std::string to_text(const RmpMessage& m);
// One JSON object, for other tools: the id, kind (spaces as '_'), model and each value named
// with its unit ("pitch_deg", "left_m_s", "ui_battery_v").
std::string to_json(const RmpMessage& m);

}  // namespace pd::fw::rmp
