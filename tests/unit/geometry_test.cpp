#include <gtest/gtest.h>

#include <numbers>

#include "core/geometry/arm_kinematics.h"
#include "core/geometry/camera_model.h"
#include "core/geometry/pose.h"

namespace pd::geo {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

TEST(CameraModel, UndistortInvertsDistortAcrossTheImage) {
  const auto c = CameraIntrinsics::elbow_camera(640, 480);
  for (double x = -0.6; x <= 0.6; x += 0.1)
    for (double y = -0.45; y <= 0.45; y += 0.1) {
      const Eigen::Vector2d xu(x, y);
      EXPECT_LT((undistort(c, distort(c, xu)) - xu).norm(), 1e-9) << x << "," << y;
    }
}

TEST(CameraModel, ProjectsThroughTheLensAndRefusesPointsBehind) {
  CameraIntrinsics c;
  c.k1 = -0.1;
  const auto centre = project(c, {0, 0, 1});
  ASSERT_TRUE(centre);
  EXPECT_NEAR(centre->x(), c.cx, 1e-12);
  // Barrel distortion pulls an off-axis point toward the centre.
  const auto off = project(c, {0.5, 0, 1});
  EXPECT_LT(off->x(), c.cx + c.fx * 0.5);
  EXPECT_NEAR(off->x(), c.cx + c.fx * 0.5 * (1 - 0.1 * 0.25), 1e-9);
  EXPECT_FALSE(project(c, {0, 0, -1}));
  const Eigen::Vector2d back = pixel_to_normalized(c, *off);
  EXPECT_NEAR(back.x(), 0.5, 1e-9);
}

TEST(CameraModel, ScalingKeepsTheFieldOfView) {
  const auto c = CameraIntrinsics::elbow_camera(640, 480);
  const auto h = CameraIntrinsics::elbow_camera(320, 240);
  const Eigen::Vector3d X(0.2, -0.1, 1.0);
  EXPECT_LT((*project(c, X) * 0.5 - *project(h, X) - Eigen::Vector2d(0.25, 0.25)).norm(), 1e-9);
}

TEST(Pose, LookAtIsARightHandedCameraFrame) {
  const Pose p = look_at({0, 0, 1}, {0, 0, 0}, {0, -1, 0});
  EXPECT_NEAR(p.linear().determinant(), 1.0, 1e-12);
  EXPECT_TRUE(p.linear().col(2).isApprox(Vec3(0, 0, -1)));
  EXPECT_TRUE(p.linear().col(1).isApprox(Vec3(0, -1, 0)));
  EXPECT_TRUE(p.linear().col(0).isApprox(Vec3(1, 0, 0)));
}

TEST(Pose, EulerConventionsRoundTrip) {
  const Vec3 ypr(0.3, -0.4, 1.1), abc(-0.7, 0.2, 2.0);
  EXPECT_LT((euler_zyx(from_euler_zyx(ypr)) - ypr).norm(), 1e-12);
  EXPECT_LT((euler_yxz(from_euler_yxz(abc)) - abc).norm(), 1e-12);
  const Mat3 R = from_euler_zyx(ypr);
  EXPECT_LT((exp_rotation(log_rotation(R)) - R).norm(), 1e-12);
  EXPECT_NEAR(rotation_angle(Mat3::Identity(), rot_x(0.25)), 0.25, 1e-12);
}

TEST(Pose, InterpolateHitsBothEnds) {
  const Pose a = look_at({0, 0, 1}, {0, 0, 0}, {0, -1, 0});
  const Pose b = make_pose(rot_z(0.5) * a.linear(), {0.2, 0.1, 0.8});
  EXPECT_TRUE(interpolate(a, b, 0.0).isApprox(a));
  EXPECT_TRUE(interpolate(a, b, 1.0).isApprox(b));
  EXPECT_NEAR(rotation_angle(interpolate(a, b, 0.5).linear(), a.linear()), 0.25, 1e-9);
}

TEST(GantryKinematics, InverseRecoversTheJointsThroughTheHandEye) {
  const Pose hand_eye = make_pose(rot_x(1.5 * kDeg) * rot_y(-1.0 * kDeg), {0.0, 0.04, 0.03});
  const GantryKinematics k(hand_eye);
  const std::vector<double> q{0.1, -0.2, 0.8, 0.4, 0.2, -0.3};
  const Pose cam = k.camera_pose(q);
  auto back = k.solve(cam, q);
  ASSERT_TRUE(back);
  for (int j = 0; j < 6; ++j) EXPECT_NEAR((*back)[j], q[j], 1e-9);
  // At zero wrist angles the camera looks down at the bench.
  const Pose home = GantryKinematics().camera_pose(std::vector<double>{0, 0, 1, 0, 0, 0});
  EXPECT_TRUE(home.linear().col(2).isApprox(Vec3(0, 0, -1)));
}

}  // namespace
}  // namespace pd::geo
