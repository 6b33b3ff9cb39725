#pragma once
// The Phantom through its HID bridge: report decode, encoder counts to joint angles with
// calibrated offsets, inkwell homing, forward kinematics to the stylus pose, sequence-gap
// counting, force output clamped to the device's limit. Over a HidConnection it survives
// unplugging: after a reconnect the sequence restarts without counting a gap, and if the
// bridge lost power (its homed bit is clear) the zeros are dropped until the next inkwell.
#include "drivers/hid/hid_device.h"
#include "drivers/phantom/master_device.h"
#include "drivers/phantom/phantom_kinematics.h"

namespace pd::drivers {

struct PhantomCalibration {
  // Joint angles of the stylus resting in the inkwell; homing maps the counts seen there to these.
  std::array<double, 6> inkwell_angles{0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
  // Counts at zero angle, until homing measures them.
  std::array<int64_t, 6> zero_counts{};
  PhantomGeometry geometry;
};

enum class PhantomState { waiting, unhomed, ready, fault };
const char* phantom_state_name(PhantomState s);

class PhantomDriver final : public MasterDevice {
 public:
  static constexpr double kMaxJointSpeed = 30.0;   // rad/s: beyond any hand on a Phantom
  static constexpr int kAcceptJumpAfter = 20;      // agreeing reports after an encoder jump
  PhantomDriver(HidDevice& device, Clock& clock, PhantomCalibration calibration = {})
      : device_(device), clock_(clock), calibration_(calibration) {}
  std::expected<std::optional<MasterState>, std::string> read(std::chrono::milliseconds timeout) override;
  std::expected<void, std::string> set_force(const std::array<double, 3>& newtons, bool enable) override;
  MasterCounters counters() const override { return counters_; }
  MasterControl control() const override { return MasterControl::position; }
  PhantomState state() const { return state_; }

 private:
  HidDevice& device_;
  Clock& clock_;
  PhantomCalibration calibration_;
  MasterCounters counters_;
  std::optional<uint16_t> last_sequence_;       // of the last report decoded (gap counting)
  std::optional<uint16_t> accepted_sequence_;   // of the last report accepted
  std::optional<std::array<int32_t, 6>> last_counts_;
  int implausible_run_ = 0;
  uint32_t epoch_ = 0;
  bool homed_ = false;
  PhantomState state_ = PhantomState::waiting;
};

}  // namespace pd::drivers
