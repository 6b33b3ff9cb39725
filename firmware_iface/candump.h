#pragma once
// candump log lines, as written by `candump -L` and read by canplayer:
//   (1700000000.000100) can0 123#DEADBEEF
// 3 hex digits: standard id; 8 hex digits: extended id (error frames carry CAN_ERR_FLAG
// 0x20000000 in it); `123#R` is a remote frame; `123##1AABB` a CAN FD frame (the digit after
// '##' its flags: 1 bit-rate switch, 2 error state); a trailing ` R` or ` T` (candump -x) says
// whether the host received or sent it. candump -d also writes lines that are not frames
// ("DROPCOUNT: dropped 3 CAN frames on 'can0' socket (total drops 3)"): candump_comment()
// tells them apart.
//
// parse_cansend() reads a frame as cansend takes it on its command line (can-utils 2020.11,
// Debian 12's): the same forms, and the forms cansend silently changes refused with the reason.
#include <cstdint>
#include <expected>
#include <optional>
#include <string>
#include <string_view>
#include <variant>

#include "firmware_iface/can_frame.h"

namespace pd::fw {

// candump -x marks each frame received (R) or sent by this host (T).
enum class CandumpDirection : uint8_t { Unknown, Rx, Tx };

struct CandumpLine {
  int64_t timestamp_us = 0;   // microseconds since the epoch of the log
  std::string interface;
  CanFrame frame;               // a classic frame; unused when `fd` is set
  CandumpDirection direction = CandumpDirection::Unknown;
  std::optional<CanFdFrame> fd = std::nullopt;   // a CAN FD frame (`ID##F...`)
  friend bool operator==(const CandumpLine&, const CandumpLine&) = default;
};

constexpr uint32_t kCanErrFlag = 0x20000000;

std::string format_candump(const CandumpLine& line);
std::expected<CandumpLine, std::string> parse_candump(std::string_view line);

// A line of a candump log that is not a frame but that candump (or a person) writes there:
// candump -d's "DROPCOUNT: ..." and '#' comments. Its text, or none for any other line.
std::optional<std::string_view> candump_comment(std::string_view line);

// candump -d's line for `dropped` frames the kernel dropped on `interface`'s socket, `total`
// since it opened, word for word as candump prints it.
std::string format_dropcount(std::string_view interface, uint32_t dropped, uint32_t total);

// A frame as cansend's argument: <id>#<data>, <id>#R[len], <id>##<flags><data>; 3 hex digits
// for a standard id, 8 for an extended one; data bytes as hex pairs, each may be preceded by a
// '.'; hex digits in either case. What cansend accepts and sends as written is accepted; what it
// refuses is refused; what it would change silently (a standard id above 0x7FF, flag bits in an
// extended id, data past the frame's maximum, characters after a remote frame's length) is
// refused naming what cansend would have done. CAN FD data of a length no DLC says is padded
// with zeros to the next one, as cansend pads it.
std::expected<std::variant<CanFrame, CanFdFrame>, std::string> parse_cansend(std::string_view text);

}  // namespace pd::fw
