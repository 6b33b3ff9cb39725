#pragma once
// A virtual HID device in the kernel through /dev/uhid: it appears to every program as a real
// device (a hidraw node, enumerable by hidapi), serving the descriptor we give it and the
// input reports we send; output reports the host writes come back as events. pd-diag's
// replay uses it to put a recording on the bus, and the kernel tests use it to test the
// hidapi backend against a real kernel.
#include <chrono>
#include <cstdint>
#include <expected>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace pd::drivers {

struct UhidIdentity {
  std::string name;     // HID_NAME, hidapi's product string
  std::string serial;   // HID_UNIQ
  // Bluetooth: hidapi 0.13 drops BUS_USB devices that have no USB parent, which uhid's never have.
  uint16_t bus = 0x05;
  uint32_t vendor_id = 0, product_id = 0;
};

class UhidDevice {
 public:
  static std::expected<std::unique_ptr<UhidDevice>, std::string> create(const UhidIdentity& id,
                                                                       std::span<const uint8_t> descriptor,
                                                                       const std::string& uhid_path = "/dev/uhid");
  ~UhidDevice();   // destroys the device (an unplug, to the host)
  std::expected<void, std::string> send_input(std::span<const uint8_t> report);
  // The next output report the host wrote, within the timeout (other events are consumed).
  std::expected<std::optional<std::vector<uint8_t>>, std::string> next_output(std::chrono::milliseconds timeout);
  // True once the kernel's HID driver has bound the device (UHID_START seen).
  std::expected<bool, std::string> wait_started(std::chrono::milliseconds timeout);

 private:
  explicit UhidDevice(int fd) : fd_(fd) {}
  std::expected<std::optional<uint32_t>, std::string> next_event(std::chrono::milliseconds timeout,
                                                                 std::vector<uint8_t>* output);
  int fd_;
  bool started_ = false;
};

}  // namespace pd::drivers
