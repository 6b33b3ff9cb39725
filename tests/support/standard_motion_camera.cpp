#include "tests/support/standard_motion_camera.h"

#include "console/sim/rig_config.h"
#include "mocks/camera/sim_camera_source.h"

namespace pd::test {

std::expected<std::unique_ptr<StandardMotionCamera>, std::string> StandardMotionCamera::create() {
  std::unique_ptr<StandardMotionCamera> c(new StandardMotionCamera);
  auto gl = render::EglContext::create_headless();
  if (!gl) return std::unexpected(gl.error());
  c->gl_ = std::move(*gl);
  auto r = mocks::SceneRenderer::create(c->scene_, c->camera_);
  if (!r) return std::unexpected(r.error());
  c->renderer_ = std::move(*r);
  const sim::RigConfig rig;
  c->renderer_->set_blur(rig.camera_blur_sigma_px);
  c->motion_ = std::make_unique<sim::StandardMotion>(sim::StandardMotion::make(c->scene_, rig.home()));
  c->kinematics_ = std::make_unique<sim::NoisyKinematics>(rig.kinematic_noise, 1);
  return c;
}

StandardMotionCamera::Shot StandardMotionCamera::shot(int k) {
  Shot s;
  const double t = k / 30.0;
  s.truth = motion_->at(t);
  s.prior = kinematics_->report(s.truth);
  s.time = TimePoint(std::chrono::microseconds(static_cast<int64_t>(t * 1e6)));
  return s;
}

std::expected<void, std::string> StandardMotionCamera::render(int k, const geo::Pose& truth, cv::Mat& rgb) {
  if (auto r = renderer_->render(truth, rgb); !r) return r;
  mocks::add_sensor_noise(rgb, sim::RigConfig{}.camera_noise_sigma, 1, static_cast<uint32_t>(k));
  return {};
}

}  // namespace pd::test
