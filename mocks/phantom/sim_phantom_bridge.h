#pragma once
// A simulated Phantom HID bridge: emits the bridge's real input reports at 1 kHz from a
// hand motion (joint angles and buttons over time) and accepts its output reports.
// The encoders' zero is arbitrary, as on the device: the host must home in the inkwell.
#include <functional>
#include <optional>

#include "drivers/clock.h"
#include "drivers/hid/hid_device.h"
#include "firmware_iface/phantom_hid_report.h"

namespace pd::mocks {

struct HandSample {
  std::array<double, 6> joints{};   // rad
  bool button1 = false;
  bool button2 = false;
  bool in_inkwell = false;
};

using HandMotion = std::function<HandSample(TimePoint)>;

class SimPhantomBridge final : public drivers::HidDevice {
 public:
  SimPhantomBridge(const Clock& clock, HandMotion hand, std::array<int32_t, 6> encoder_zero = {},
                   Duration period = std::chrono::milliseconds(1));
  // The next report that is due by now; reports the reader fell behind on are lost, as
  // from a full USB buffer (the sequence counter shows the gap).
  std::expected<std::optional<std::vector<uint8_t>>, std::string> read(std::chrono::milliseconds timeout) override;
  std::expected<void, std::string> write(std::span<const uint8_t> report) override;
  std::string name() const override { return "sim-phantom"; }
  const std::optional<fw::phantom::OutputReport>& last_output() const { return last_output_; }

 private:
  const Clock& clock_;
  HandMotion hand_;
  std::array<int32_t, 6> zero_;
  Duration period_;
  TimePoint next_due_;
  uint16_t sequence_ = 0;
  std::optional<fw::phantom::OutputReport> last_output_;
};

}  // namespace pd::mocks
