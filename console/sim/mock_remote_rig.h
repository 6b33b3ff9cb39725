#pragma once
// The remote site's mock hardware, as pd-sim and pd-remote both build it: the camera
// carrier on simulated pucks behind the real WAM driver, and the mock camera on its last
// link rendering the synthetic scene from where the simulated arm truly holds it.
#include <expected>
#include <functional>
#include <memory>
#include <string>

#include "console/sim/rig_config.h"
#include "core/geometry/arm_kinematics.h"
#include "core/site/remote_model.h"
#include "drivers/camera/camera_driver.h"
#include "drivers/wam/wam_driver.h"
#include "mocks/camera/sim_camera_source.h"
#include "mocks/scene/scene_renderer.h"
#include "mocks/wam/sim_arm.h"

namespace pd::sim {

struct MockRemoteRig {
  // The camera's true pose when a frame is exposed: by default from the simulated arm's
  // joints (a caller with the arm on another thread passes what that thread publishes).
  using TruePose = std::function<geo::Pose()>;
  // Needs a current GL context (the renderer's).
  static std::expected<std::unique_ptr<MockRemoteRig>, std::string> create(const RigConfig& rig, Clock& clock,
                                                                           int width, int height, uint64_t seed,
                                                                           TruePose true_pose = {});
  geo::Pose true_camera_pose() const { return kinematics.camera_pose(arm->q()); }

  mocks::SyntheticScene scene;
  geo::CameraIntrinsics camera;
  geo::GantryKinematics kinematics;
  std::unique_ptr<mocks::SceneRenderer> renderer;
  std::unique_ptr<mocks::SimArm> arm;
  std::unique_ptr<drivers::WamDriver> wam;
  std::unique_ptr<mocks::SimCameraSource> camera_source;
  std::unique_ptr<drivers::CameraDriver> camera_driver;

 private:
  MockRemoteRig(const RigConfig& rig, int width, int height);
};

// The remote site's reconstruction for this rig: its priors as uncertain as the arm's
// reported camera pose is.
site::RemoteModelConfig remote_model_config(const RigConfig& rig, const geo::CameraIntrinsics& camera);

}  // namespace pd::sim
