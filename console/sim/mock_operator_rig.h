#pragma once
// The operator site's mock hardware, as pd-sim and pd-console both build it: a scripted hand
// moving the mock Phantom (real HID reports) through the standard motion, read by the real
// Phantom driver. The encoders start at an arbitrary zero, as after power-up.
#include <memory>

#include "console/sim/rig_config.h"
#include "console/sim/scripted_operator.h"
#include "drivers/phantom/phantom_driver.h"
#include "mocks/phantom/sim_phantom_bridge.h"
#include "mocks/scene/synthetic_scene.h"

namespace pd::sim {

struct MockOperatorRig {
  // The hand starts its script at `start`; `at_rest`: it lifts the stylus and holds it still.
  MockOperatorRig(const RigConfig& rig, const mocks::SyntheticScene& scene, Clock& clock, TimePoint start, uint64_t seed,
                  bool at_rest = false);
  teleop::TeleopConfig teleop;
  ScriptedOperator human;
  mocks::SimPhantomBridge bridge;
  drivers::PhantomDriver master;

 private:
  static teleop::TeleopConfig teleop_config(const RigConfig& rig);
};

}  // namespace pd::sim
