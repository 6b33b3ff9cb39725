#pragma once
// The mock camera along pd-sim's standard motion, frame by frame at 30 Hz, without the rest
// of the rig: the truth it saw from, what the arm's noisy kinematics say of it, and its image
// (rendered, blurred and noisy as pd-sim's camera). For the reconstruction's tests and bench.
#include <expected>
#include <memory>
#include <string>

#include <opencv2/core.hpp>

#include "console/sim/kinematic_noise.h"
#include "console/sim/standard_motion.h"
#include "core/render/egl_context.h"
#include "drivers/clock.h"
#include "mocks/scene/scene_renderer.h"

namespace pd::test {

class StandardMotionCamera {
 public:
  static std::expected<std::unique_ptr<StandardMotionCamera>, std::string> create();

  struct Shot {
    geo::Pose truth, prior;
    TimePoint time;
  };
  // Frame k's poses. Call in order, once per frame: the kinematic noise is one sequence.
  Shot shot(int k);
  // Frame k's image from `truth`, RGB.
  std::expected<void, std::string> render(int k, const geo::Pose& truth, cv::Mat& rgb);

  const geo::CameraIntrinsics& camera() const { return camera_; }
  const mocks::SyntheticScene& scene() const { return scene_; }

 private:
  StandardMotionCamera() = default;
  std::unique_ptr<render::EglContext> gl_;
  mocks::SyntheticScene scene_ = mocks::SyntheticScene::workbench();
  geo::CameraIntrinsics camera_ = geo::CameraIntrinsics::elbow_camera(640, 480);
  std::unique_ptr<mocks::SceneRenderer> renderer_;
  std::unique_ptr<sim::StandardMotion> motion_;
  std::unique_ptr<sim::NoisyKinematics> kinematics_;
};

}  // namespace pd::test
