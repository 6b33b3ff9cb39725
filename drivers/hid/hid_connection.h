#pragma once
// A HID device that survives unplugging: a read or write error closes the device, the
// connection says "disconnected" once and then looks for the same device (by serial when it
// has one, else by path) every `retry` until it returns, and reopens it. Each reopen starts a
// new epoch, so drivers can tell that what follows is not continuous with what came before.
#include "drivers/clock.h"
#include "drivers/hid/hid_device.h"

namespace pd::drivers {

enum class HidLinkState { searching, connected, disconnected };
const char* link_state_name(HidLinkState s);

struct HidConnectionCounters {
  uint64_t connects = 0;        // successful opens, the first included
  uint64_t disconnects = 0;
  uint64_t open_failures = 0;   // the device was listed but would not open
  uint64_t enumerate_failures = 0;
  uint64_t read_errors = 0;
  uint64_t write_errors = 0;
  uint64_t writes_dropped = 0;  // written while disconnected
};

class HidConnection final : public HidDevice {
 public:
  HidConnection(HidBackend& backend, HidMatch match, Clock& clock,
                Duration retry = std::chrono::milliseconds(250));
  // While no device is open this waits out the timeout (so a loop does not spin) and tries
  // to reopen when a retry is due. Returns an error once per disconnection.
  std::expected<std::optional<std::vector<uint8_t>>, std::string> read(std::chrono::milliseconds timeout) override;
  std::expected<void, std::string> write(std::span<const uint8_t> report) override;
  std::expected<std::vector<uint8_t>, std::string> report_descriptor() override;
  std::string name() const override;

  // Opens now if a matching device is present (does not wait for a retry to be due).
  std::expected<void, std::string> connect();
  HidLinkState state() const { return state_; }
  uint32_t epoch() const override { return epoch_; }   // 0 before the first open
  const std::optional<HidDeviceInfo>& device_info() const { return info_; }
  const HidConnectionCounters& counters() const { return counters_; }
  const std::string& last_error() const { return last_error_; }

 private:
  void drop(const std::string& why);
  HidBackend& backend_;
  HidMatch match_;
  Clock& clock_;
  Duration retry_;
  std::unique_ptr<HidDevice> device_;
  std::optional<HidDeviceInfo> info_;
  std::vector<uint8_t> descriptor_;
  HidLinkState state_ = HidLinkState::searching;
  uint32_t epoch_ = 0;
  TimePoint next_try_{};
  HidConnectionCounters counters_;
  std::string last_error_;
};

}  // namespace pd::drivers
