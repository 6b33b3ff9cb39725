#include "console/sim/mock_remote_rig.h"

#include <algorithm>
#include <numbers>

#include <fmt/format.h>

namespace pd::sim {

MockRemoteRig::MockRemoteRig(const RigConfig& rig, int width, int height)
    : scene(mocks::SyntheticScene::workbench()),
      camera(geo::CameraIntrinsics::elbow_camera(width, height)),
      kinematics(rig.hand_eye(), rig.reach_m) {}

std::expected<std::unique_ptr<MockRemoteRig>, std::string> MockRemoteRig::create(const RigConfig& rig, Clock& clock,
                                                                                 int width, int height, uint64_t seed,
                                                                                 TruePose true_pose) {
  std::unique_ptr<MockRemoteRig> r(new MockRemoteRig(rig, width, height));
  auto renderer = mocks::SceneRenderer::create(r->scene, r->camera);
  if (!renderer) return std::unexpected(renderer.error());
  r->renderer = std::move(*renderer);
  r->renderer->set_blur(rig.camera_blur_sigma_px);

  // The arm: a 6-DOF camera carrier on simulated pucks, camera on the last link.
  const geo::Pose home = rig.home();
  const auto q_home = r->kinematics.solve(home, std::vector<double>(6, 0.0));
  if (!q_home) return std::unexpected(std::string("arm.home: the home camera pose is out of the arm's reach"));
  auto arm_config = drivers::WamConfig::carrier6();
  // The driver limits the camera's speed through the same kinematics the remote site uses.
  arm_config.camera_pose = [k = r->kinematics](const Eigen::VectorXd& q) {
    return k.camera_pose(std::span<const double>(q.data(), static_cast<size_t>(q.size())));
  };
  for (int j = 0; j < 6; ++j)
    if ((*q_home)[j] < arm_config.joint_min[j] || (*q_home)[j] > arm_config.joint_max[j])
      return std::unexpected(fmt::format("arm.home: joint {} would be at {:.3f}, outside [{}, {}] (move home_eye_m)",
                                         j + 1, (*q_home)[j], arm_config.joint_min[j], arm_config.joint_max[j]));
  r->arm = std::make_unique<mocks::SimArm>(mocks::SimArmSpec::carrier6(*q_home), &clock);
  r->wam = std::make_unique<drivers::WamDriver>(r->arm->bus(), clock, arm_config);

  if (!true_pose) true_pose = [m = r.get()] { return m->true_camera_pose(); };
  r->camera_source = std::make_unique<mocks::SimCameraSource>(
      clock, *r->renderer, std::move(true_pose),
      mocks::SimCameraConfig{rig.camera_fps, rig.camera_noise_sigma, seed});
  r->camera_driver = std::make_unique<drivers::CameraDriver>(*r->camera_source, 0);
  return r;
}

site::RemoteModelConfig remote_model_config(const RigConfig& rig, const geo::CameraIntrinsics& camera) {
  constexpr double kDeg = std::numbers::pi / 180.0;
  site::RemoteModelConfig c;
  auto& rc = c.recon;
  rc.tracker.camera = camera;
  rc.tracker.prior_sigma_m = std::max(rig.kinematic_noise.sigma_m, 1e-4);
  rc.tracker.prior_sigma_rad = std::max(rig.kinematic_noise.sigma_deg, 0.01) * kDeg;
  rc.mapper.ba.prior_sigma_m = rc.tracker.prior_sigma_m;
  rc.mapper.ba.prior_sigma_rad = rc.tracker.prior_sigma_rad;
  return c;
}

}  // namespace pd::sim
