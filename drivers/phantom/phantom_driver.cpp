#include "drivers/phantom/phantom_driver.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "firmware_iface/phantom_hid_report.h"

namespace pd::drivers {

namespace ph = fw::phantom;

const char* phantom_state_name(PhantomState s) {
  switch (s) {
    case PhantomState::waiting: return "waiting";
    case PhantomState::unhomed: return "unhomed";
    case PhantomState::ready: return "ready";
    case PhantomState::fault: return "fault";
  }
  return "?";
}

std::expected<std::optional<MasterState>, std::string> PhantomDriver::read(std::chrono::milliseconds timeout) {
  auto bytes = device_.read(timeout);
  if (!bytes) {
    ++counters_.read_errors;
    state_ = PhantomState::waiting;
    return std::unexpected(bytes.error());
  }
  if (!*bytes) return std::optional<MasterState>{};
  auto report = ph::decode_input(**bytes);
  if (!report) {
    ++counters_.bad_reports;
    return std::unexpected(fmt::format("{}: {}", device_.name(), report.error()));
  }
  if (device_.epoch() != epoch_) {
    // A new connection: its sequence is not a continuation of the old one's, and a bridge
    // that lost power has new encoder zeros (it says so by clearing its homed bit).
    if (epoch_ != 0) ++counters_.reconnects;
    epoch_ = device_.epoch();
    last_sequence_.reset();
    accepted_sequence_.reset();
    last_counts_.reset();
    if (homed_ && !(report->status & ph::kStatusHomed)) {
      homed_ = false;
      ++counters_.homing_lost;
    }
  }
  if (last_sequence_) {
    // Modulo 2^16: a forward step of up to half the range is loss, more is a repeat or reorder.
    const uint16_t step = static_cast<uint16_t>(report->sequence - *last_sequence_);
    if (step == 0 || step > 0x8000) ++counters_.out_of_order;
    else counters_.sequence_gaps += step - 1u;
  }
  last_sequence_ = report->sequence;
  // Reports since the last one accepted (lost or dropped): the time a joint had to move in,
  // and, when long, a discontinuity for teleop.
  uint32_t lost = 0;
  if (accepted_sequence_) {
    const uint16_t step = static_cast<uint16_t>(report->sequence - *accepted_sequence_);
    if (step != 0 && step <= 0x8000) lost = step - 1u;
  }
  // No hand moves a joint this fast: a report that says so is garbage from the bridge, not
  // motion, and must not reach teleop. Encoders that jumped and stay there (a slipped belt, a
  // bridge bug) are taken after a run of agreeing reports, as a discontinuity (re-anchor).
  if (last_counts_) {
    const double window_s = 1e-3 * (lost + 1.0);
    for (int j = 0; j < ph::kJointCount; ++j) {
      const double cpr = j < 3 ? ph::kActuatedCountsPerRad : ph::kGimbalCountsPerRad;
      const double moved = std::abs(double(int64_t{report->counts[j]} - (*last_counts_)[j])) / cpr;
      if (moved <= kMaxJointSpeed * window_s) continue;
      if (++implausible_run_ < kAcceptJumpAfter) {
        ++counters_.bad_reports;
        ++counters_.implausible_reports;
        return std::unexpected(fmt::format("{}: joint {} moved {:.3f} rad in {} report(s), faster than {} rad/s: dropped",
                                           device_.name(), j + 1, moved, lost + 1, kMaxJointSpeed));
      }
      lost = UINT32_MAX;   // accepted as a new start: nothing before it is continuous with it
      break;
    }
  }
  implausible_run_ = 0;
  last_counts_ = report->counts;
  accepted_sequence_ = report->sequence;
  ++counters_.reports;

  MasterState s;
  s.time = clock_.now();
  s.sequence = report->sequence;
  s.lost_before = lost;
  s.device_fault = report->status & (ph::kStatusEncoderFault | ph::kStatusOverheat);
  if (s.device_fault) ++counters_.device_faults;
  s.epoch = epoch_;
  s.buttons = report->buttons & (ph::kButton1 | ph::kButton2);
  s.button1 = report->buttons & ph::kButton1;
  s.clutch = s.button1;
  s.button2 = report->buttons & ph::kButton2;
  s.in_inkwell = report->buttons & ph::kInkwell;
  // Resting in the inkwell puts the stylus at a known pose: that is the homing. Counts from a
  // faulted encoder home nothing. (The bridge's own "homed" bit is no substitute: after a
  // host restart the bridge may say homed while this driver has no zeros.)
  if (s.in_inkwell && !s.device_fault) {
    for (int j = 0; j < ph::kJointCount; ++j) {
      const double cpr = j < 3 ? ph::kActuatedCountsPerRad : ph::kGimbalCountsPerRad;
      calibration_.zero_counts[j] = static_cast<int64_t>(report->counts[j]) -
                                    static_cast<int64_t>(std::llround(calibration_.inkwell_angles[j] * cpr));
    }
    homed_ = true;
  }
  s.homed = homed_;
  for (int j = 0; j < ph::kJointCount; ++j) {
    const double cpr = j < 3 ? ph::kActuatedCountsPerRad : ph::kGimbalCountsPerRad;
    s.joints[j] = static_cast<double>(static_cast<int64_t>(report->counts[j]) - calibration_.zero_counts[j]) / cpr;
  }
  s.stylus = phantom_fk(s.joints, calibration_.geometry);
  state_ = s.device_fault ? PhantomState::fault : homed_ ? PhantomState::ready : PhantomState::unhomed;
  return std::optional<MasterState>{s};
}

std::expected<void, std::string> PhantomDriver::set_force(const std::array<double, 3>& newtons, bool enable) {
  ph::OutputReport r;
  for (int i = 0; i < 3; ++i) {
    // Clamp before rounding: a huge value must saturate, not wrap to full force the other way.
    const double mn = std::isfinite(newtons[i]) ? newtons[i] * 1000.0 : 0.0;
    const double limited = std::clamp(mn, -double(ph::kMaxForceMilliNewton), double(ph::kMaxForceMilliNewton));
    r.force_milli[i] = static_cast<int16_t>(std::lround(limited));
  }
  r.motors_enabled = enable;
  const auto bytes = ph::encode_output(r);
  return device_.write(bytes);
}

}  // namespace pd::drivers
