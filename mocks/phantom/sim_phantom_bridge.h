#pragma once
// A simulated Phantom HID bridge: serves the bridge's report descriptor, emits its input
// reports at 1 kHz from a hand motion (joint angles and buttons over time) and accepts its
// output reports. The encoders' zero is arbitrary, as on the device: the host must home in
// the inkwell. Power cycling (plug(true)) moves the zeros, restarts the sequence and clears
// the bridge's homed bit until the stylus is in the inkwell again.
#include <functional>
#include <optional>

#include "firmware_iface/phantom_hid_report.h"
#include "mocks/hid/sim_hid_peripheral.h"

namespace pd::mocks {

struct HandSample {
  std::array<double, 6> joints{};   // rad
  bool button1 = false;
  bool button2 = false;
  bool in_inkwell = false;
};

using HandMotion = std::function<HandSample(TimePoint)>;

class SimPhantomBridge final : public SimHidPeripheral {
 public:
  SimPhantomBridge(const Clock& clock, HandMotion hand, std::array<int32_t, 6> encoder_zero = {},
                   Duration period = std::chrono::milliseconds(1), std::string serial = "PD-SIM-0001");
  const std::optional<fw::phantom::OutputReport>& last_output() const { return last_output_; }
  void set_encoder_fault(bool on) { encoder_fault_ = on; }

 protected:
  // Every report due by now, in order (the host's queue holds kHostQueueDepth).
  void produce(TimePoint now, std::deque<std::vector<uint8_t>>& out) override;
  std::expected<void, std::string> consume(std::span<const uint8_t> report) override;
  void on_plug(bool power_cycled) override;

 private:
  HandMotion hand_;
  std::array<int32_t, 6> zero_;
  Duration period_;
  TimePoint next_due_;
  uint16_t sequence_ = 0;
  bool homed_ = false;
  bool encoder_fault_ = false;
  uint32_t power_ups_ = 0;
  std::optional<fw::phantom::OutputReport> last_output_;
};

}  // namespace pd::mocks
