#include "core/geometry/phantom_kinematics.h"

#include <cmath>
#include <numbers>

namespace pd::geo {
namespace {

// Orientation of the forearm's end, where the gimbal is mounted.
Mat3 arm_rotation(const PhantomJoints& q) { return rot_y(q[0]) * rot_x(-q[2]); }

}  // namespace

Pose phantom_fk(const PhantomJoints& q, const PhantomGeometry& g) {
  // The shoulder angle q1 lifts the upper arm; the elbow angle q2 is measured from the
  // vertical (as on the Omni, whose second actuator drives the forearm through a linkage).
  const double r = g.upper_arm * std::cos(q[1]) + g.forearm * std::sin(q[2]);
  const double h = g.upper_arm * std::sin(q[1]) - g.forearm * std::cos(q[2]);
  const Vec3 p(r * std::sin(q[0]), h, r * std::cos(q[0]));
  return make_pose(arm_rotation(q) * from_euler_yxz({q[3], q[4], q[5]}), p);
}

std::optional<PhantomJoints> phantom_ik(const Pose& stylus, const PhantomGeometry& g) {
  const Vec3 p = stylus.translation();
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
  const Vec3 gimbal = euler_yxz(arm_rotation(q).transpose() * stylus.linear());
  q[3] = gimbal[0];
  q[4] = gimbal[1];
  q[5] = gimbal[2];
  return q;
}

}  // namespace pd::geo
