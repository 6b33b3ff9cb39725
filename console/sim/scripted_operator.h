#pragma once
// A simulated operator's hand on the Phantom: starts with the stylus in the inkwell (homing),
// lifts it to a comfortable pose with the clutch held, releases the clutch, then moves the
// stylus so that the teleop mapping commands the standard motion.
#include <atomic>
#include <functional>

#include "console/sim/standard_motion.h"
#include "drivers/phantom/phantom_kinematics.h"
#include "core/teleop/teleop_mapping.h"
#include "mocks/phantom/sim_phantom_bridge.h"

namespace pd::sim {

class ScriptedOperator {
 public:
  static constexpr double kInkwellUntil = 0.05;   // s
  static constexpr double kClutchUntil = 0.5;     // s: lifting the stylus out with the clutch held

  ScriptedOperator(StandardMotion motion, teleop::TeleopConfig teleop, const geo::Pose& home_camera, TimePoint start,
                   drivers::PhantomJoints inkwell, drivers::PhantomJoints hand_home);
  mocks::HandSample hand(TimePoint t);
  // As a person does, the hand keeps the stylus in the inkwell until the master says it is
  // homed (at least kInkwellUntil): a console whose master thread first reads late, after the
  // bridge dropped the inkwell's reports, would otherwise never home and command nothing but
  // a clutched master. The script's clock then starts late by as much. Called from the
  // thread that calls hand() (the master driver's: the bridge asks for hands as it reads).
  void wait_for_homing(std::function<bool()> master_homed) { master_homed_ = std::move(master_homed); }
  double homing_delay_s() const { return delay_s_.load(); }
  // The camera pose the operator intends at t (the script).
  geo::Pose intended(TimePoint t) const;
  uint64_t unreachable() const { return unreachable_; }

 private:
  StandardMotion motion_;
  teleop::TeleopMapping inverse_;
  TimePoint start_;
  drivers::PhantomJoints inkwell_, home_, last_;
  uint64_t unreachable_ = 0;
  std::function<bool()> master_homed_;
  bool lifted_ = false;                 // out of the inkwell: the delay below is fixed
  std::atomic<double> delay_s_{0.0};    // how much later than kInkwellUntil it left the inkwell
};

}  // namespace pd::sim
