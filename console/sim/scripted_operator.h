#pragma once
// A simulated operator's hand on the Phantom: starts with the stylus in the inkwell (homing),
// lifts it to a comfortable pose with the clutch held, releases the clutch, then moves the
// stylus so that the teleop mapping commands the standard motion.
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
  // The camera pose the operator intends at t (the script).
  geo::Pose intended(TimePoint t) const;
  uint64_t unreachable() const { return unreachable_; }

 private:
  StandardMotion motion_;
  teleop::TeleopMapping inverse_;
  TimePoint start_;
  drivers::PhantomJoints inkwell_, home_, last_;
  uint64_t unreachable_ = 0;
};

}  // namespace pd::sim
