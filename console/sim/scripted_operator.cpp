#include "console/sim/scripted_operator.h"

#include <algorithm>

namespace pd::sim {

ScriptedOperator::ScriptedOperator(StandardMotion motion, teleop::TeleopConfig teleop, const geo::Pose& home_camera,
                                   TimePoint start, drivers::PhantomJoints inkwell, drivers::PhantomJoints hand_home)
    : motion_(std::move(motion)), inverse_(teleop, home_camera), start_(start), inkwell_(inkwell), home_(hand_home),
      last_(hand_home) {
  inverse_.anchor(drivers::phantom_fk(hand_home), home_camera);
}

geo::Pose ScriptedOperator::intended(TimePoint t) const {
  return motion_.at(std::max(0.0, seconds(t - start_) - delay_s_.load() - kClutchUntil));
}

mocks::HandSample ScriptedOperator::hand(TimePoint t) {
  double s = seconds(t - start_);
  mocks::HandSample h;
  if (!lifted_ && s >= kInkwellUntil) {
    if (master_homed_ && !master_homed_()) {
      h.joints = inkwell_;   // not homed yet: the stylus stays where homing reads it
      h.in_inkwell = true;
      h.button1 = true;
      return h;
    }
    lifted_ = true;
    delay_s_ = s - kInkwellUntil > 0.02 ? s - kInkwellUntil : 0.0;   // a report's lateness is no delay
  }
  s -= delay_s_.load();
  if (s < kInkwellUntil) {
    h.joints = inkwell_;
    h.in_inkwell = true;
    h.button1 = true;
    return h;
  }
  if (s < kClutchUntil) {
    const double u = (s - kInkwellUntil) / (kClutchUntil - kInkwellUntil);
    for (int j = 0; j < 6; ++j) h.joints[j] = inkwell_[j] + u * u * (3 - 2 * u) * (home_[j] - inkwell_[j]);
    h.button1 = true;
    return h;
  }
  if (auto q = drivers::phantom_ik(inverse_.stylus_for(intended(t)))) last_ = *q;
  else ++unreachable_;   // the hand stays where it was: the master's workspace ends there
  h.joints = last_;
  return h;
}

}  // namespace pd::sim
