#pragma once
// The HID transport: one device's input reports in, output reports out. A report is what the
// device defines, report id in byte 0 when its descriptor uses ids (as hidraw delivers them).
// Backends: hidapi over hidraw (real), simulated devices (mocks), both behind HidBackend.
#include <chrono>
#include <cstdint>
#include <expected>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace pd::drivers {

struct HidDeviceInfo {
  std::string path;              // backend-specific: /dev/hidrawN for hidapi-hidraw
  uint16_t vendor_id = 0, product_id = 0;
  std::string serial, manufacturer, product;
  uint16_t usage_page = 0, usage = 0;   // of the top-level application collection
  int interface_number = -1;
};

class HidDevice {
 public:
  virtual ~HidDevice() = default;
  // Waits at most `timeout` for one input report; an empty optional means none came.
  virtual std::expected<std::optional<std::vector<uint8_t>>, std::string> read(std::chrono::milliseconds timeout) = 0;
  virtual std::expected<void, std::string> write(std::span<const uint8_t> report) = 0;
  // The raw report descriptor, as the device serves it.
  virtual std::expected<std::vector<uint8_t>, std::string> report_descriptor() = 0;
  virtual std::string name() const = 0;
  // Which connection reports come over: changes when the device was reopened, so what follows
  // is not continuous with what came before (sequence counters restart, state may be lost).
  virtual uint32_t epoch() const { return 1; }
};

class HidBackend {
 public:
  virtual ~HidBackend() = default;
  virtual std::expected<std::vector<HidDeviceInfo>, std::string> enumerate() = 0;
  virtual std::expected<std::unique_ptr<HidDevice>, std::string> open(const HidDeviceInfo& info) = 0;
  virtual std::string name() const = 0;
};

// Which device to use: any field left empty matches anything.
struct HidMatch {
  std::optional<uint16_t> vendor_id, product_id;
  std::string serial;
  std::string path;
  bool matches(const HidDeviceInfo& d) const {
    return (!vendor_id || *vendor_id == d.vendor_id) && (!product_id || *product_id == d.product_id) &&
           (serial.empty() || serial == d.serial) && (path.empty() || path == d.path);
  }
};

}  // namespace pd::drivers
