#include "mocks/phantom/sim_phantom_bridge.h"

#include <cmath>

namespace pd::mocks {

namespace ph = fw::phantom;

namespace {
drivers::HidDeviceInfo bridge_info(std::string serial) {
  drivers::HidDeviceInfo i;
  i.path = "sim:phantom:" + serial;
  i.vendor_id = ph::kVendorId;
  i.product_id = ph::kProductId;
  i.serial = std::move(serial);
  i.manufacturer = "PD";
  i.product = "PD Phantom bridge (simulated)";
  i.usage_page = ph::kUsagePage;
  i.usage = ph::kUsageBridge;
  i.interface_number = 0;
  return i;
}
}  // namespace

SimPhantomBridge::SimPhantomBridge(const Clock& clock, HandMotion hand, std::array<int32_t, 6> encoder_zero,
                                   Duration period, std::string serial)
    : SimHidPeripheral(clock, bridge_info(std::move(serial)), ph::report_descriptor()),
      hand_(std::move(hand)), zero_(encoder_zero), period_(period), next_due_(clock.now()) {}

void SimPhantomBridge::on_plug(bool power_cycled) {
  const TimePoint now = clock_.now();
  if (power_cycled) {
    ++power_ups_;
    for (int j = 0; j < ph::kJointCount; ++j) zero_[j] += static_cast<int32_t>(977 * power_ups_ * (j + 1));
    sequence_ = 0;
    homed_ = false;
  } else if (now > next_due_) {
    // The bridge kept its servo loop running while off the bus: its counter moved on.
    sequence_ = static_cast<uint16_t>(sequence_ + (now - next_due_) / period_ + 1);
  }
  next_due_ = now;
}

void SimPhantomBridge::produce(TimePoint now, std::deque<std::vector<uint8_t>>& out) {
  if (now < next_due_) return;
  // Every report due by now, one per period; beyond what the host's queue holds the oldest
  // are lost (the sequence counter shows the gap).
  int64_t due = (now - next_due_) / period_ + 1;
  if (due > static_cast<int64_t>(kHostQueueDepth)) {
    const int64_t skipped = due - static_cast<int64_t>(kHostQueueDepth);
    sequence_ = static_cast<uint16_t>(sequence_ + skipped);
    next_due_ += skipped * period_;
    due = kHostQueueDepth;
  }
  for (int64_t k = 0; k < due; ++k) {
    const TimePoint sample_time = next_due_;
    next_due_ += period_;
    const HandSample h = hand_(sample_time);
    if (h.in_inkwell) homed_ = true;
    ph::InputReport r;
    r.sequence = sequence_++;
    r.status = static_cast<uint8_t>((last_output_ && last_output_->motors_enabled ? ph::kStatusMotorsEnabled : 0) |
                                    (homed_ ? ph::kStatusHomed : 0) | (encoder_fault_ ? ph::kStatusEncoderFault : 0));
    r.buttons = (h.button1 ? ph::kButton1 : 0) | (h.button2 ? ph::kButton2 : 0) | (h.in_inkwell ? ph::kInkwell : 0);
    for (int j = 0; j < ph::kJointCount; ++j) {
      const double cpr = j < 3 ? ph::kActuatedCountsPerRad : ph::kGimbalCountsPerRad;
      r.counts[j] = zero_[j] + static_cast<int32_t>(std::lround(h.joints[j] * cpr));
    }
    const auto bytes = ph::encode_input(r);
    out.emplace_back(bytes.begin(), bytes.end());
  }
}

std::expected<void, std::string> SimPhantomBridge::consume(std::span<const uint8_t> report) {
  auto r = ph::decode_output(report);
  if (!r) return std::unexpected(r.error());
  last_output_ = *r;
  return {};
}

}  // namespace pd::mocks
