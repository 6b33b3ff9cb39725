#pragma once
// Kinematics of the Phantom master (Omni-type): base yaw, shoulder and elbow actuated;
// a three-axis gimbal at the tip. Base frame: x right, y up, z toward the operator.
#include <array>
#include <optional>

#include "core/geometry/pose.h"

namespace pd::geo {

struct PhantomGeometry {
  double upper_arm = 0.135;   // m, shoulder to elbow
  double forearm = 0.135;     // m, elbow to gimbal centre
};

using PhantomJoints = std::array<double, 6>;

// Stylus (gimbal centre) pose in the base frame.
Pose phantom_fk(const PhantomJoints& q, const PhantomGeometry& g = {});
// Empty when the point is out of reach.
std::optional<PhantomJoints> phantom_ik(const Pose& stylus, const PhantomGeometry& g = {});

}  // namespace pd::geo
