#pragma once
// What a CAN frame on a WAM bus means, decoded without context: who talks to whom, which
// kind of message, which property, which values. Shared by every tool that shows traffic.
#include <array>
#include <cstdint>
#include <expected>
#include <string>

#include "firmware_iface/can_frame.h"
#include "firmware_iface/puck_protocol.h"

namespace pd::fw::puck {

enum class MessageKind { Get, Set, Reply, Position, PackedTorques };
const char* kind_name(MessageKind k);

struct PuckMessage {
  Address address;
  MessageKind kind = MessageKind::Get;
  int property_id = -1;
  std::string property;              // the name from the property table, or "?<id>"
  int32_t value = 0;                 // SET, reply and position
  std::array<int32_t, 4> torques{};  // packed torques
};

// Fails, saying why, for frames that are no puck message (extended, error or remote frames,
// lengths no message has).
std::expected<PuckMessage, std::string> describe(const CanFrame& f);

// One line for people: "host -> puck 3: SET MODE = 2".
std::string to_text(const PuckMessage& m);
// One JSON object, for other tools.
std::string to_json(const PuckMessage& m);

}  // namespace pd::fw::puck
