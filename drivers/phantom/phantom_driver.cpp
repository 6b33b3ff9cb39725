#include "drivers/phantom/phantom_driver.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "firmware_iface/phantom_hid_report.h"

namespace pd::drivers {

namespace ph = fw::phantom;

std::expected<std::optional<MasterState>, std::string> PhantomDriver::read(std::chrono::milliseconds timeout) {
  auto bytes = device_.read(timeout);
  if (!bytes) {
    ++counters_.read_errors;
    return std::unexpected(fmt::format("{}: {}", device_.name(), bytes.error()));
  }
  if (!*bytes) return std::optional<MasterState>{};
  auto report = ph::decode_input(**bytes);
  if (!report) {
    ++counters_.bad_reports;
    return std::unexpected(fmt::format("{}: {}", device_.name(), report.error()));
  }
  ++counters_.reports;
  if (last_sequence_) {
    const uint16_t gap = static_cast<uint16_t>(report->sequence - *last_sequence_ - 1);
    counters_.sequence_gaps += gap;
  }
  last_sequence_ = report->sequence;

  MasterState s;
  s.time = clock_.now();
  s.sequence = report->sequence;
  s.button1 = report->buttons & ph::kButton1;
  s.button2 = report->buttons & ph::kButton2;
  s.in_inkwell = report->buttons & ph::kInkwell;
  // Resting in the inkwell puts the stylus at a known pose: that is the homing.
  if (s.in_inkwell) {
    for (int j = 0; j < ph::kJointCount; ++j) {
      const double cpr = j < 3 ? ph::kActuatedCountsPerRad : ph::kGimbalCountsPerRad;
      calibration_.zero_counts[j] =
          report->counts[j] - static_cast<int32_t>(std::lround(calibration_.inkwell_angles[j] * cpr));
    }
    homed_ = true;
  }
  s.homed = homed_ || (report->status & ph::kStatusHomed);
  for (int j = 0; j < ph::kJointCount; ++j) {
    const double cpr = j < 3 ? ph::kActuatedCountsPerRad : ph::kGimbalCountsPerRad;
    s.joints[j] = (report->counts[j] - calibration_.zero_counts[j]) / cpr;
  }
  return std::optional<MasterState>{s};
}

std::expected<void, std::string> PhantomDriver::set_force(const std::array<double, 3>& newtons, bool enable) {
  ph::OutputReport r;
  for (int i = 0; i < 3; ++i) {
    const double mn = std::isfinite(newtons[i]) ? newtons[i] * 1000.0 : 0.0;
    r.force_milli[i] = static_cast<int16_t>(std::clamp<double>(std::lround(mn), -ph::kMaxForceMilliNewton, ph::kMaxForceMilliNewton));
  }
  r.motors_enabled = enable;
  const auto bytes = ph::encode_output(r);
  return device_.write(bytes);
}

}  // namespace pd::drivers
