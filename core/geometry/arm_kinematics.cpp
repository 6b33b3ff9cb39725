#include "core/geometry/arm_kinematics.h"

#include <cmath>
#include <numbers>

namespace pd::geo {
namespace {

// Wrist mount: at zero angles the flange z axis points down at the bench.
const Mat3& mount() {
  static const Mat3 m = rot_x(std::numbers::pi);
  return m;
}

double unwrap_near(double a, double ref) {
  while (a - ref > std::numbers::pi) a -= 2.0 * std::numbers::pi;
  while (a - ref < -std::numbers::pi) a += 2.0 * std::numbers::pi;
  return a;
}

}  // namespace

GantryKinematics::GantryKinematics(Pose T_flange_camera, double reach)
    : T_flange_camera_(T_flange_camera), reach_(reach) {}

Pose GantryKinematics::camera_pose(std::span<const double> q) const {
  const Pose flange = make_pose(from_euler_zyx({q[3], q[4], q[5]}) * mount(), Vec3(q[0], q[1], q[2]));
  return flange * T_flange_camera_;
}

std::optional<std::vector<double>> GantryKinematics::solve(const Pose& camera, std::span<const double> seed) const {
  const Pose flange = camera * T_flange_camera_.inverse();
  Vec3 ypr = euler_zyx(flange.linear() * mount().transpose());
  if (std::abs(std::abs(ypr[1]) - std::numbers::pi / 2) < 1e-6) return std::nullopt;   // wrist singularity
  std::vector<double> q{flange.translation().x(), flange.translation().y(), flange.translation().z(),
                        ypr[0], ypr[1], ypr[2]};
  if (seed.size() == 6) {
    q[3] = unwrap_near(q[3], seed[3]);
    q[5] = unwrap_near(q[5], seed[5]);
  }
  return q;
}

}  // namespace pd::geo
