#pragma once
// The CAN transport: frames out, frames in. Backends: SocketCAN (real), SimCanBus (mocks).
#include <chrono>
#include <expected>
#include <optional>
#include <string>

#include "firmware_iface/can_frame.h"

namespace pd::drivers {

class CanBus {
 public:
  virtual ~CanBus() = default;
  virtual std::expected<void, std::string> send(const fw::CanFrame& frame) = 0;
  // Waits at most `timeout` for a frame; an empty optional means none came.
  virtual std::expected<std::optional<fw::CanFrame>, std::string> receive(std::chrono::microseconds timeout) = 0;
  virtual std::string name() const = 0;
};

}  // namespace pd::drivers
