// The mock camera's renderer against the camera model, and the plane warp against it.
#include <gtest/gtest.h>

#include <numbers>

#include <opencv2/imgproc.hpp>

#include "core/predict/image_quality.h"
#include "core/predict/plane_warp.h"
#include "core/render/egl_context.h"
#include "mocks/camera/sim_camera_source.h"
#include "mocks/scene/scene_renderer.h"

namespace pd {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

class SceneRenderTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto gl = render::EglContext::create_headless();
    ASSERT_TRUE(gl) << gl.error();
    gl_ = std::move(*gl);
    scene_ = new mocks::SyntheticScene(mocks::SyntheticScene::workbench());
    camera_ = geo::CameraIntrinsics::elbow_camera(320, 240);
    auto r = mocks::SceneRenderer::create(*scene_, camera_);
    ASSERT_TRUE(r) << r.error();
    renderer_ = std::move(*r);
  }
  static void TearDownTestSuite() {
    renderer_.reset();
    gl_.reset();
    delete scene_;
  }
  static cv::Mat render(const geo::Pose& pose) {
    cv::Mat out;
    auto r = renderer_->render(pose, out);
    EXPECT_TRUE(r) << r.error();
    return out;
  }
  static inline std::unique_ptr<render::EglContext> gl_;
  static inline std::unique_ptr<mocks::SceneRenderer> renderer_;
  static inline mocks::SyntheticScene* scene_ = nullptr;
  static inline geo::CameraIntrinsics camera_;
};

TEST_F(SceneRenderTest, LetterCardsAppearWhereTheDistortedCameraModelProjectsThem) {
  ASSERT_EQ(scene_->targets.size(), 4u);
  for (const auto& t : scene_->targets) {
    // Off-centre, so the lens distortion matters.
    const geo::Pose pose = geo::look_at(t.centre + geo::Vec3(0.06, 0.05, 0.25), t.centre + geo::Vec3(0.06, 0.05, 0),
                                        {0, -1, 0});
    const cv::Mat img = render(pose);
    cv::Mat grey;
    cv::cvtColor(img, grey, cv::COLOR_RGB2GRAY);
    // A point on the card's white margin, between its black border and the letter.
    const geo::Vec3 margin = t.centre + geo::Vec3(-0.38 * t.size, 0.0, 0.0);
    const auto px = geo::project(camera_, pose.inverse() * margin);
    ASSERT_TRUE(px);
    ASSERT_GT(px->x(), 2);
    ASSERT_LT(px->x(), camera_.width - 3);
    const uchar v = grey.at<uchar>(static_cast<int>(std::lround(px->y())), static_cast<int>(std::lround(px->x())));
    EXPECT_GT(v, 170) << "letter " << t.letter << " at pixel " << px->transpose();
    // Without distortion the same point would land elsewhere by more than a pixel.
    geo::CameraIntrinsics pinhole = camera_;
    pinhole.k1 = pinhole.k2 = pinhole.p1 = pinhole.p2 = pinhole.k3 = 0;
    EXPECT_GT((*geo::project(pinhole, pose.inverse() * margin) - *px).norm(), 1.0);
  }
}

TEST_F(SceneRenderTest, PureRotationIsPredictedExactlyByThePlaneWarp) {
  // A rotation about the camera centre needs no depth: any plane gives the true view.
  const geo::Pose a = geo::look_at({0.05, 0.02, 0.7}, {0.0, 0.0, 0.0}, {0, -1, 0});
  geo::Pose b = a;
  b.linear() = a.linear() * geo::rot_y(4.0 * kDeg) * geo::rot_x(-3.0 * kDeg) * geo::rot_z(5.0 * kDeg);
  const cv::Mat img_a = render(a), img_b = render(b);
  predict::PlaneWarp warp(camera_);
  cv::Mat predicted;
  ASSERT_TRUE(warp.warp(img_a, camera_, a, b, predict::fronto_parallel_plane(a, 0.8), predicted));
  cv::Mat valid;
  cv::cvtColor(predicted, valid, cv::COLOR_RGB2GRAY);
  valid = valid > 0;
  cv::erode(valid, valid, cv::Mat(), {-1, -1}, 3);
  cv::Mat p_masked, b_masked, a_masked;
  predicted.copyTo(p_masked, valid);
  img_b.copyTo(b_masked, valid);
  img_a.copyTo(a_masked, valid);
  EXPECT_GT(cv::countNonZero(valid), 0.6 * valid.total());
  const double predicted_psnr = predict::psnr_db(p_masked, b_masked);
  EXPECT_GT(predicted_psnr, 27.0);
  EXPECT_GT(predicted_psnr, predict::psnr_db(a_masked, b_masked) + 8.0);
}

TEST_F(SceneRenderTest, TranslationOverTheBenchIsPredictedBetterThanTheOldView) {
  const geo::Pose a = geo::look_at({0.0, 0.0, 0.75}, {0.0, 0.0, 0.0}, {0, -1, 0});
  geo::Pose b = a;
  b.translation() += geo::Vec3(0.06, -0.03, -0.02);
  const cv::Mat img_a = render(a), img_b = render(b);
  predict::PlaneWarp warp(camera_);
  cv::Mat predicted;
  ASSERT_TRUE(warp.warp(img_a, camera_, a, b, predict::fronto_parallel_plane(a, 0.68), predicted));
  EXPECT_GT(predict::psnr_db(predicted, img_b), predict::psnr_db(img_a, img_b) + 3.0);
}

TEST_F(SceneRenderTest, SensorNoiseIsDeterministicPerFrame) {
  const geo::Pose a = geo::look_at({0.0, 0.0, 0.75}, {0.0, 0.0, 0.0}, {0, -1, 0});
  cv::Mat x = render(a), y = x.clone(), z = x.clone();
  mocks::add_sensor_noise(x, 2.0, 7, 3);
  mocks::add_sensor_noise(y, 2.0, 7, 3);
  mocks::add_sensor_noise(z, 2.0, 7, 4);
  EXPECT_EQ(cv::norm(x, y, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(x, z, cv::NORM_INF), 0.0);
}

}  // namespace
}  // namespace pd
