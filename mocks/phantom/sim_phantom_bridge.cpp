#include "mocks/phantom/sim_phantom_bridge.h"

#include <cmath>

namespace pd::mocks {

namespace ph = fw::phantom;

SimPhantomBridge::SimPhantomBridge(const Clock& clock, HandMotion hand, std::array<int32_t, 6> encoder_zero,
                                   Duration period)
    : clock_(clock), hand_(std::move(hand)), zero_(encoder_zero), period_(period), next_due_(clock.now()) {}

std::expected<std::optional<std::vector<uint8_t>>, std::string> SimPhantomBridge::read(std::chrono::milliseconds) {
  const TimePoint now = clock_.now();
  if (now < next_due_) return std::optional<std::vector<uint8_t>>{};
  // Skip reports that were due while nobody read: one report per period, the newest.
  const auto missed = (now - next_due_) / period_;
  sequence_ = static_cast<uint16_t>(sequence_ + missed);
  const TimePoint sample_time = next_due_ + missed * period_;
  next_due_ = sample_time + period_;

  const HandSample h = hand_(sample_time);
  ph::InputReport r;
  r.sequence = sequence_++;
  r.status = ph::kStatusMotorsEnabled;
  r.buttons = (h.button1 ? ph::kButton1 : 0) | (h.button2 ? ph::kButton2 : 0) | (h.in_inkwell ? ph::kInkwell : 0);
  for (int j = 0; j < ph::kJointCount; ++j) {
    const double cpr = j < 3 ? ph::kActuatedCountsPerRad : ph::kGimbalCountsPerRad;
    r.counts[j] = zero_[j] + static_cast<int32_t>(std::lround(h.joints[j] * cpr));
  }
  const auto bytes = ph::encode_input(r);
  return std::optional<std::vector<uint8_t>>{std::vector<uint8_t>(bytes.begin(), bytes.end())};
}

std::expected<void, std::string> SimPhantomBridge::write(std::span<const uint8_t> report) {
  auto r = ph::decode_output(report);
  if (!r) return std::unexpected(r.error());
  last_output_ = *r;
  return {};
}

}  // namespace pd::mocks
