#pragma once
// Linux SocketCAN raw socket. Thin for now: open, bind, send, receive with a timeout.
// Error filters, kernel timestamps and bus-off recovery come with the WAM issue.
#include <memory>

#include "drivers/can/can_bus.h"

namespace pd::drivers {

class SocketCanBus final : public CanBus {
 public:
  static std::expected<std::unique_ptr<SocketCanBus>, std::string> open(const std::string& interface);
  ~SocketCanBus() override;
  std::expected<void, std::string> send(const fw::CanFrame& frame) override;
  std::expected<std::optional<fw::CanFrame>, std::string> receive(std::chrono::microseconds timeout) override;
  std::string name() const override { return interface_; }

 private:
  SocketCanBus(int fd, std::string interface) : fd_(fd), interface_(std::move(interface)) {}
  int fd_;
  std::string interface_;
};

}  // namespace pd::drivers
