#pragma once
// pd-diag's decoders of candump logs (`can decode` for the WAM's pucks, `base decode` for the
// Segway RMP): the log read line by line (bounded: a line past 1024 characters is no log),
// candump's own notes (DROPCOUNT, '#' comments) passed through, CAN FD lines said to be none of
// the traffic, and each classic frame given to the bus's decoder, one line out per line in.
#include <expected>
#include <functional>
#include <istream>
#include <string>
#include <string_view>

#include "firmware_iface/can_frame.h"

namespace pd::diag {

// A frame in words: for people, and as a JSON object ("{...}") for other tools.
struct DecodedFrame {
  std::string text;
  std::string json;
};
using FrameDecoder = std::function<std::expected<DecodedFrame, std::string>(const fw::CanFrame&)>;

// `traffic` names what the decoder reads ("puck traffic", "RMP traffic") and `fd_reason` why
// CAN FD frames are not it. Exit status: 0 when every frame decoded, else 1.
int decode_candump_log(std::istream& in, bool json, const FrameDecoder& decode, std::string_view traffic,
                       std::string_view fd_reason);

}  // namespace pd::diag
