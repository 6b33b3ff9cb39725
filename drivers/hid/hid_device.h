#pragma once
// The HID transport: input reports in, output reports out, report id in byte 0.
// Backends: hidraw (real), SimPhantomBridge (mocks).
#include <chrono>
#include <cstdint>
#include <expected>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace pd::drivers {

class HidDevice {
 public:
  virtual ~HidDevice() = default;
  // Waits at most `timeout` for one input report; an empty optional means none came.
  virtual std::expected<std::optional<std::vector<uint8_t>>, std::string> read(std::chrono::milliseconds timeout) = 0;
  virtual std::expected<void, std::string> write(std::span<const uint8_t> report) = 0;
  virtual std::string name() const = 0;
};

}  // namespace pd::drivers
