#include <gtest/gtest.h>

#include <numbers>

#include "drivers/phantom/phantom_kinematics.h"
#include "core/teleop/pose_limiter.h"
#include "core/teleop/teleop_mapping.h"

namespace pd::teleop {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

geo::Pose camera_home() { return geo::look_at({0, 0, 0.85}, {0, 0, 0}, {0, -1, 0}); }
geo::Pose stylus_home() { return drivers::phantom_fk({0, 0.25, 0.45, 0, 0, 0}); }
geo::Pose moved(const geo::Pose& p, const geo::Vec3& d) {
  geo::Pose q = p;
  q.translation() += d;
  return q;
}

TEST(TeleopMapping, ScalesMasterMotionIntoTheCameraFrame) {
  TeleopConfig cfg;
  cfg.translation_scale = 4.0;
  TeleopMapping m(cfg, camera_home());
  m.update(stylus_home(), false);   // engages here
  // Stylus 1 cm to the operator's right: the camera moves 4 cm along its own x axis.
  const geo::Pose& d = m.update(moved(stylus_home(), {0.01, 0, 0}), false);
  EXPECT_LT((d.translation() - (camera_home().translation() + camera_home().linear().col(0) * 0.04)).norm(), 1e-12);
  // Stylus pushed away from the operator (-z): the camera moves forward along its view.
  const geo::Pose& f = m.update(moved(stylus_home(), {0, 0, -0.01}), false);
  EXPECT_LT((f.translation() - (camera_home().translation() + camera_home().linear().col(2) * 0.04)).norm(), 1e-12);
}

TEST(TeleopMapping, ClutchFreesTheMasterWithoutAJump) {
  TeleopMapping m(TeleopConfig{}, camera_home());
  m.update(stylus_home(), false);
  const geo::Pose a = m.update(moved(stylus_home(), {0.02, 0, 0}), false);
  // Clutched: the hand goes back, the camera stays.
  EXPECT_TRUE(m.update(stylus_home(), true).isApprox(a));
  EXPECT_FALSE(m.engaged());
  // Released at the new hand position: still no jump, then motion continues from there.
  EXPECT_TRUE(m.update(stylus_home(), false).isApprox(a));
  const geo::Pose b = m.update(moved(stylus_home(), {0.01, 0, 0}), false);
  EXPECT_NEAR((b.translation() - a.translation()).norm(), 0.04, 1e-12);
}

TEST(TeleopMapping, RotationsFollowAndTheInverseMapAgrees) {
  TeleopMapping m(TeleopConfig{}, camera_home());
  m.update(stylus_home(), false);
  geo::Pose s = stylus_home();
  s.linear() = geo::rot_y(10 * kDeg) * s.linear();
  s.translation() += geo::Vec3(0.01, 0.02, -0.015);
  const geo::Pose d = m.update(s, false);
  EXPECT_NEAR(geo::rotation_angle(d.linear(), camera_home().linear()), 10 * kDeg, 1e-9);
  EXPECT_TRUE(m.stylus_for(d).isApprox(s, 1e-9));
}

TEST(TeleopMapping, TheFourDofWamTakesOnlyTheFirstThreeMasterDofs) {
  TeleopConfig cfg;
  cfg.dofs = TeleopDofs::translation_only;
  TeleopMapping m(cfg, camera_home());
  m.update(stylus_home(), false);
  geo::Pose s = stylus_home();
  s.linear() = geo::rot_y(20 * kDeg) * geo::rot_x(10 * kDeg) * s.linear();   // the gimbal turns
  s.translation() += geo::Vec3(0.01, 0, 0);
  const geo::Pose d = m.update(s, false);
  EXPECT_LT(geo::rotation_angle(d.linear(), camera_home().linear()), 1e-12);
  EXPECT_NEAR((d.translation() - camera_home().translation()).norm(), 0.04, 1e-12);
  // Rate control likewise ignores twist.
  Eigen::Matrix<double, 6, 1> r;
  r << 0, 0, 0, 1, 1, 1;
  EXPECT_LT(geo::rotation_angle(m.update_rate(r, false, 0.5).linear(), camera_home().linear()), 1e-12);
}

TEST(TeleopMapping, RateControlIntegratesDeflectionInTheCameraFrame) {
  TeleopConfig cfg;
  cfg.rate_speed = 0.1;
  cfg.rate_angular_speed = 0.5;
  TeleopMapping m(cfg, camera_home());
  Eigen::Matrix<double, 6, 1> r = Eigen::Matrix<double, 6, 1>::Zero();
  r[2] = -0.5;   // half deflection away from the operator: forward
  for (int k = 0; k < 1000; ++k) m.update_rate(r, false, 0.001);
  const geo::Vec3 moved_by = m.desired().translation() - camera_home().translation();
  EXPECT_LT((moved_by - camera_home().linear().col(2) * 0.05).norm(), 1e-9);   // 0.5 x 0.1 m/s x 1 s
  // Clutched: nothing moves, whatever the deflection.
  const geo::Pose held = m.desired();
  r << 1, 1, 1, 1, 1, 1;
  EXPECT_TRUE(m.update_rate(r, true, 0.1).isApprox(held));
  // A yaw deflection (about the master's up axis) turns the camera about its own -y (image up).
  r << 0, 0, 0, 0, 1, 0;
  const geo::Pose turned = m.update_rate(r, false, 0.2);
  EXPECT_NEAR(geo::rotation_angle(turned.linear(), held.linear()), 0.1, 1e-9);
  // Beyond-range and non-finite input do not run away.
  r << 50, 0, 0, 0, 0, 0;
  const geo::Pose before = m.desired();
  EXPECT_NEAR((m.update_rate(r, false, 0.1).translation() - before.translation()).norm(), 0.01, 1e-12);
  r[0] = NAN;
  EXPECT_TRUE(m.update_rate(r, false, 0.1).isApprox(m.desired()));
  EXPECT_TRUE(m.desired().matrix().allFinite());
}

TEST(PoseLimiter, NeverExceedsTheSpeedLimitsAndArrives) {
  PoseLimits lim;
  PoseLimiter l(lim, camera_home());
  geo::Pose target = camera_home();
  target.translation() += geo::Vec3(0.4, -0.2, -0.3);
  target.linear() = geo::rot_z(80 * kDeg) * target.linear();
  geo::Pose prev = camera_home();
  const double dt = 0.002;
  double max_v = 0, max_w = 0;
  for (int i = 0; i < 3000; ++i) {
    const geo::Pose p = l.step(target, dt);
    max_v = std::max(max_v, (p.translation() - prev.translation()).norm() / dt);
    max_w = std::max(max_w, geo::rotation_angle(p.linear(), prev.linear()) / dt);
    prev = p;
  }
  EXPECT_LE(max_v, lim.max_speed + 1e-9);
  EXPECT_LE(max_w, lim.max_angular_speed + 1e-9);
  EXPECT_GT(max_v, 0.9 * lim.max_speed);
  EXPECT_LT((prev.translation() - target.translation()).norm(), 1e-6);
  EXPECT_LT(geo::rotation_angle(prev.linear(), target.linear()), 1e-6);
}

}  // namespace
}  // namespace pd::teleop
