#pragma once
// Any 6-DOF HID controller as a rate master: a 3Dconnexion SpaceMouse, or any device whose
// report descriptor declares Generic Desktop X, Y, Z, Rx, Ry, Rz. The layout comes from the
// device's own descriptor, so split reports (translation in report 1, rotation in report 2,
// older SpaceMice) and combined ones (all six in report 1) need no special case. Each axis is
// scaled to [-1, 1] by its logical range (unsigned ranges about their middle), passed through
// a dead-band, and mapped to a master axis with a sign from the configuration (devices differ
// in which way is "up"). What cannot be a deflection is refused, never clamped into one: a
// report of the wrong length, a value far outside its declared range. A value in a field's
// null state, or one not refreshed for `stale_after`, counts as zero. A deflection that was
// already held when the device (re)connected is not a command: after a connect the axes read
// zero until the cap has been at rest (a zero report, or the device silent for `held_window`
// after connecting, which is how a SpaceMouse at rest behaves).
#include <array>
#include <memory>

#include "drivers/hid/hid_device.h"
#include "drivers/phantom/master_device.h"
#include "firmware_iface/hid_descriptor.h"

namespace pd::drivers {

struct Hid6DofAxis {
  uint16_t source = fw::hid::gd::kX;   // Generic Desktop usage the master axis reads
  double sign = 1.0;                   // +1 or -1
  double gain = 1.0;                   // after the dead-band
};

struct Hid6DofConfig {
  // Master axes vx vy vz wx wy wz (x right, y up, z toward the operator).
  std::array<Hid6DofAxis, 6> axes;
  double dead_band = 0.08;   // fraction of full scale ignored around zero
  int clutch_button = 1;     // 1-based Button usage; 0: no clutch
  // An axis not refreshed this long reads zero (a lost "released" report must not leave the
  // camera moving, whatever other reports keep coming).
  Duration stale_after = std::chrono::milliseconds(250);
  // A deflected SpaceMouse reports every few milliseconds: axis data within this time of a
  // connect means the cap was held when it connected.
  Duration held_window = std::chrono::milliseconds(100);
  // 3Dconnexion's convention: +X right, +Y toward the user, +Z pushing down; likewise for
  // the rotations. The master frame has y up and z toward the operator.
  static Hid6DofConfig for_3dconnexion();
  std::expected<void, std::string> validate() const;
};

enum class Hid6DofState { waiting, ready };

class Hid6DofDriver final : public MasterDevice {
 public:
  // Reads the device's descriptor and finds its axes; fails naming the missing usages.
  static std::expected<std::unique_ptr<Hid6DofDriver>, std::string> create(HidDevice& device, Clock& clock,
                                                                           Hid6DofConfig config);
  Hid6DofDriver(const Hid6DofDriver&) = delete;   // its field references point into itself
  Hid6DofDriver& operator=(const Hid6DofDriver&) = delete;
  std::expected<std::optional<MasterState>, std::string> read(std::chrono::milliseconds timeout) override;
  std::expected<void, std::string> set_force(const std::array<double, 3>& newtons, bool enable) override;
  MasterCounters counters() const override { return counters_; }
  MasterControl control() const override { return MasterControl::rate; }
  Hid6DofState state() const { return state_; }
  // Raw deflection per source axis X..Rz in [-1, 1], before dead-band and mapping.
  const std::array<double, 6>& raw_axes() const { return raw_; }

 private:
  Hid6DofDriver(HidDevice& device, Clock& clock, Hid6DofConfig config) : device_(device), clock_(clock), config_(config) {}
  std::expected<void, std::string> load_layout();
  HidDevice& device_;
  Clock& clock_;
  Hid6DofConfig config_;
  fw::hid::ReportDescriptor descriptor_;
  std::array<fw::hid::FieldRef, 6> axis_fields_{};   // X Y Z Rx Ry Rz
  std::vector<fw::hid::FieldRef> button_fields_;     // Button page elements, input
  std::array<double, 6> raw_{};
  std::array<TimePoint, 6> raw_time_{};
  TimePoint rate_time_{};
  TimePoint epoch_start_{};
  bool armed_ = false;             // the cap has been at rest since the connect
  uint64_t axis_reports_in_epoch_ = 0;
  uint32_t buttons_ = 0;
  uint32_t epoch_ = 0;
  uint32_t sequence_ = 0;
  MasterCounters counters_;
  Hid6DofState state_ = Hid6DofState::waiting;
};

}  // namespace pd::drivers
