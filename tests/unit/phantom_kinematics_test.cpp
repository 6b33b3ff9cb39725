#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "drivers/phantom/phantom_kinematics.h"

namespace pd::drivers {
namespace {

TEST(PhantomKinematics, KnownConfigurations) {
  const PhantomGeometry g;
  // All joints at zero: upper arm horizontal forward, forearm hanging down.
  const Eigen::Isometry3d zero = phantom_fk({0, 0, 0, 0, 0, 0});
  EXPECT_TRUE(zero.translation().isApprox(Eigen::Vector3d(0, -g.forearm, g.upper_arm)));
  EXPECT_TRUE(zero.linear().isApprox(Eigen::Matrix3d::Identity()));
  // Base yaw of 90 degrees swings the tip onto +x.
  const Eigen::Isometry3d yawed = phantom_fk({std::numbers::pi / 2, 0, 0, 0, 0, 0});
  EXPECT_LT((yawed.translation() - Eigen::Vector3d(g.upper_arm, -g.forearm, 0)).norm(), 1e-12);
  // Elbow at 90 degrees: forearm forward too, tip at the full reach.
  const Eigen::Isometry3d stretched = phantom_fk({0, 0, std::numbers::pi / 2, 0, 0, 0});
  EXPECT_LT((stretched.translation() - Eigen::Vector3d(0, 0, g.upper_arm + g.forearm)).norm(), 1e-12);
}

TEST(PhantomKinematics, InverseRecoversTheJoints) {
  for (const PhantomJoints q : {PhantomJoints{0.0, 0.25, 0.45, 0.0, 0.0, 0.0}, PhantomJoints{0.4, 0.1, 0.8, 0.3, -0.2, 0.5},
                                PhantomJoints{-0.6, 0.5, 0.3, -0.4, 0.3, -1.0}}) {
    auto back = phantom_ik(phantom_fk(q));
    ASSERT_TRUE(back);
    for (int j = 0; j < 6; ++j) EXPECT_NEAR((*back)[j], q[j], 1e-9) << "joint " << j;
  }
  EXPECT_FALSE(phantom_ik(Eigen::Isometry3d(Eigen::Translation3d(0, 0, 0.5))));   // beyond reach
}

TEST(PhantomKinematics, ShoulderLiftAndGimbalAtKnownAngles) {
  const PhantomGeometry g;
  // Shoulder lifted 90 degrees: the upper arm points up, the forearm still hangs from the elbow.
  const Eigen::Isometry3d up = phantom_fk({0, std::numbers::pi / 2, 0, 0, 0, 0});
  EXPECT_LT((up.translation() - Eigen::Vector3d(0, g.upper_arm - g.forearm, 0)).norm(), 1e-12);
  // Gimbal yaw alone turns the stylus about the vertical, leaving the tip where it was.
  const Eigen::Isometry3d yaw = phantom_fk({0, 0, 0, std::numbers::pi / 2, 0, 0});
  EXPECT_LT((yaw.translation() - phantom_fk({0, 0, 0, 0, 0, 0}).translation()).norm(), 1e-12);
  EXPECT_LT((yaw.linear() * Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitX()).norm(), 1e-12);
  // A 45-degree elbow with the shoulder level: tip at l1 + l2 sin 45 forward, l2 cos 45 down.
  const Eigen::Isometry3d e45 = phantom_fk({0, 0, std::numbers::pi / 4, 0, 0, 0});
  const double s = std::sqrt(0.5);
  EXPECT_LT((e45.translation() - Eigen::Vector3d(0, -g.forearm * s, g.upper_arm + g.forearm * s)).norm(), 1e-12);
}

}  // namespace
}  // namespace pd::drivers
