#pragma once
// Kinematics of the Phantom master (Omni-type): base yaw, shoulder and elbow actuated;
// a three-axis gimbal at the tip. Base frame: x right, y up, z toward the operator.
// In the driver, not core/geometry: the driver reports the stylus pose (drivers may not use
// core), so the pose is plain Eigen.
#include <array>
#include <optional>

#include <Eigen/Geometry>

namespace pd::drivers {

struct PhantomGeometry {
  double upper_arm = 0.135;   // m, shoulder to elbow
  double forearm = 0.135;     // m, elbow to gimbal centre
};

using PhantomJoints = std::array<double, 6>;

// Stylus (gimbal centre) pose in the base frame.
Eigen::Isometry3d phantom_fk(const PhantomJoints& q, const PhantomGeometry& g = {});
// Empty when the point is out of reach.
std::optional<PhantomJoints> phantom_ik(const Eigen::Isometry3d& stylus, const PhantomGeometry& g = {});

}  // namespace pd::drivers
