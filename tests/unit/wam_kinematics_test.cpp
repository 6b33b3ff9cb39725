// The WAM elbow camera's kinematics: the chain agrees with the driver's own camera pose (the
// published DH model), and the inverse finds poses the arm can take, within its limits, from
// nearby seeds; a pose out of reach is no solution.
#include <gtest/gtest.h>

#include <random>

#include "console/remote/wam_rig.h"

namespace pd::remote {
namespace {

struct Arm {
  drivers::WamConfig config;
  drivers::WamModel model;
};

class WamKinematics : public ::testing::TestWithParam<const char*> {
 protected:
  Arm arm() const {
    return std::string(GetParam()) == "wam4" ? Arm{drivers::WamConfig::wam4(), drivers::WamModel::wam4()}
                                             : Arm{drivers::WamConfig::wam7(), drivers::WamModel::wam7()};
  }
  std::vector<double> random_q(const drivers::WamConfig& c, std::mt19937_64& rng) const {
    std::vector<double> q;
    for (size_t i = 0; i < c.joint_min.size(); ++i)
      q.push_back(std::uniform_real_distribution<double>(c.joint_min[i] + 0.2, c.joint_max[i] - 0.2)(rng));
    return q;
  }
};

TEST_P(WamKinematics, TheChainAgreesWithTheDriversCameraPose) {
  const Arm a = arm();
  const auto k = wam_camera_kinematics(a.model, a.config, drivers::default_elbow_camera_mount());
  EXPECT_EQ(k.dof(), a.model.dof());
  std::mt19937_64 rng(3);
  for (int i = 0; i < 100; ++i) {
    const auto q = random_q(a.config, rng);
    const Eigen::VectorXd qv = Eigen::Map<const Eigen::VectorXd>(q.data(), static_cast<Eigen::Index>(q.size()));
    EXPECT_LT((k.camera_pose(q).matrix() - a.config.camera_pose(qv).matrix()).norm(), 1e-12);
  }
}

TEST_P(WamKinematics, TheInverseReachesPosesTheArmCanTakeWithinItsLimits) {
  const Arm a = arm();
  const auto k = wam_camera_kinematics(a.model, a.config, drivers::default_elbow_camera_mount());
  std::mt19937_64 rng(5);
  std::normal_distribution<double> nudge(0.0, 0.15);
  int solved = 0;
  for (int i = 0; i < 200; ++i) {
    const auto q = random_q(a.config, rng);
    const geo::Pose target = k.camera_pose(q);
    std::vector<double> seed = q;
    for (double& v : seed) v += nudge(rng);
    const auto s = k.solve(target, seed);
    if (!s) continue;
    ++solved;
    const geo::Pose got = k.camera_pose(*s);
    EXPECT_LT((got.translation() - target.translation()).norm(), 1e-3);
    EXPECT_LT(geo::rotation_angle(got.linear(), target.linear()), 0.002);
    // Within the limits, or no further out than the seed was (an arm resting on a stop).
    for (int j = 0; j < 4; ++j) {
      EXPECT_GE((*s)[j], std::min(a.config.joint_min[j], seed[j]));
      EXPECT_LE((*s)[j], std::max(a.config.joint_max[j], seed[j]));
    }
    // Joints past the forearm do not move the camera: they stay where they were.
    for (size_t j = 4; j < s->size(); ++j) EXPECT_EQ((*s)[j], seed[j]);
  }
  EXPECT_GE(solved, 190) << "from a seed within 0.15 rad, nearly always";
}

TEST_P(WamKinematics, TheFoldedArmOnItsStopsIsItsOwnSolution) {
  const Arm a = arm();
  const auto k = wam_camera_kinematics(a.model, a.config, drivers::default_elbow_camera_mount());
  std::vector<double> folded(static_cast<size_t>(k.dof()), 0.0);
  folded[1] = -2.0;   // on the stops of joints 2 and 4, outside the soft limits
  folded[3] = 3.1;
  const auto s = k.solve(k.camera_pose(folded), folded);
  ASSERT_TRUE(s);
  for (size_t j = 0; j < folded.size(); ++j) EXPECT_NEAR((*s)[j], folded[j], 1e-9) << "joint " << j + 1;
}

TEST_P(WamKinematics, APoseOutOfReachIsNoSolutionAndABrokenOneNeither) {
  const Arm a = arm();
  const auto k = wam_camera_kinematics(a.model, a.config, drivers::default_elbow_camera_mount());
  std::vector<double> seed(static_cast<size_t>(k.dof()), 0.0);
  seed[3] = 1.5;
  geo::Pose far = geo::Pose::Identity();
  far.translation() = geo::Vec3(3.0, 0, 0);
  EXPECT_FALSE(k.solve(far, seed));
  geo::Pose broken = geo::Pose::Identity();
  broken.translation().x() = std::nan("");
  EXPECT_FALSE(k.solve(broken, seed));
}

INSTANTIATE_TEST_SUITE_P(Arms, WamKinematics, ::testing::Values("wam4", "wam7"));

}  // namespace
}  // namespace pd::remote
