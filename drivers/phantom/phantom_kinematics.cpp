#include "drivers/phantom/phantom_kinematics.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace pd::drivers {
namespace {

Eigen::Matrix3d rot(double a, const Eigen::Vector3d& axis) { return Eigen::AngleAxisd(a, axis).toRotationMatrix(); }

// Orientation of the forearm's end, where the gimbal is mounted.
Eigen::Matrix3d arm_rotation(const PhantomJoints& q) {
  return rot(q[0], Eigen::Vector3d::UnitY()) * rot(-q[2], Eigen::Vector3d::UnitX());
}

// The gimbal: R = Ry(a) Rx(b) Rz(c).
Eigen::Matrix3d gimbal_rotation(double a, double b, double c) {
  return rot(a, Eigen::Vector3d::UnitY()) * rot(b, Eigen::Vector3d::UnitX()) * rot(c, Eigen::Vector3d::UnitZ());
}

}  // namespace

Eigen::Isometry3d phantom_fk(const PhantomJoints& q, const PhantomGeometry& g) {
  // The shoulder angle q1 lifts the upper arm; the elbow angle q2 is measured from the
  // vertical (as on the Omni, whose second actuator drives the forearm through a linkage).
  const double r = g.upper_arm * std::cos(q[1]) + g.forearm * std::sin(q[2]);
  const double h = g.upper_arm * std::sin(q[1]) - g.forearm * std::cos(q[2]);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = arm_rotation(q) * gimbal_rotation(q[3], q[4], q[5]);
  T.translation() = Eigen::Vector3d(r * std::sin(q[0]), h, r * std::cos(q[0]));
  return T;
}

std::optional<PhantomJoints> phantom_ik(const Eigen::Isometry3d& stylus, const PhantomGeometry& g) {
  const Eigen::Vector3d p = stylus.translation();
  PhantomJoints q{};
  q[0] = std::atan2(p.x(), p.z());
  const double r = std::hypot(p.x(), p.z());
  const double h = p.y();
  // r = l1 cos(a) + l2 cos(b), h = l1 sin(a) + l2 sin(b) with a = q1, b = q2 - pi/2.
  const double d2 = r * r + h * h;
  const double l1 = g.upper_arm, l2 = g.forearm;
  const double c = (d2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2);   // cos(b - a)
  if (c < -1.0 || c > 1.0) return std::nullopt;
  const double ba = -std::acos(c);   // elbow bends below the upper arm
  const double a = std::atan2(h, r) - std::atan2(l2 * std::sin(ba), l1 + l2 * std::cos(ba));
  q[1] = a;
  q[2] = a + ba + std::numbers::pi / 2.0;
  const Eigen::Matrix3d R = arm_rotation(q).transpose() * stylus.linear();
  q[4] = std::asin(std::clamp(-R(1, 2), -1.0, 1.0));
  q[3] = std::atan2(R(0, 2), R(2, 2));
  q[5] = std::atan2(R(1, 0), R(1, 1));
  return q;
}

}  // namespace pd::drivers
