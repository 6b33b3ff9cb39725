#include "console/sim/mock_operator_rig.h"

namespace pd::sim {
namespace {

const drivers::PhantomJoints kInkwell{0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
const drivers::PhantomJoints kHandHome{0.0, 0.25, 0.45, 0.0, 0.0, 0.0};

drivers::PhantomCalibration calibration() {
  drivers::PhantomCalibration c;
  c.inkwell_angles = kInkwell;
  return c;
}

std::array<int32_t, 6> encoder_zero(uint64_t seed) {
  return {static_cast<int32_t>(seed * 7919 % 20000) - 10000, 1234, -4321, 321, -123, 77};
}

}  // namespace

teleop::TeleopConfig MockOperatorRig::teleop_config(const RigConfig& rig) {
  teleop::TeleopConfig t;
  t.translation_scale = rig.teleop_translation_scale;
  t.rotation_scale = rig.teleop_rotation_scale;
  return t;
}

MockOperatorRig::MockOperatorRig(const RigConfig& rig, const mocks::SyntheticScene& scene, Clock& clock,
                                 TimePoint start, uint64_t seed, bool at_rest)
    : teleop(teleop_config(rig)),
      human(at_rest ? StandardMotion::hold(rig.home()) : StandardMotion::make(scene, rig.home()), teleop, rig.home(), start, kInkwell, kHandHome),
      bridge(clock, [this](TimePoint t) { return human.hand(t); }, encoder_zero(seed)),
      master(bridge, clock, calibration()) {
  human.wait_for_homing([this] { return master.state() == drivers::PhantomState::ready; });
}

}  // namespace pd::sim
