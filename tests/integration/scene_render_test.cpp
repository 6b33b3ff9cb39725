// The mock camera's renderer against the camera model, and the plane warp against it.
#include <gtest/gtest.h>

#include <numbers>

#include <opencv2/imgproc.hpp>

#include "core/predict/image_quality.h"
#include "core/predict/plane_warp.h"
#include "core/render/egl_context.h"
#include "mocks/camera/sim_camera_source.h"
#include "mocks/scene/scene_renderer.h"
#include "tests/support/bench_scene_test.h"

namespace pd {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

using SceneRenderTest = test::BenchSceneTest<320, 240>;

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

TEST_F(SceneRenderTest, TheLensPassAppliesTheCameraModelsDistortion) {
  // The same view through an ideal pinhole of the same focal length, resampled through the
  // camera model (distorted pixel -> undistorted ray -> pinhole pixel), must match what the
  // renderer's lens pass produced; the pinhole image as it is must not.
  geo::CameraIntrinsics pinhole = camera_;
  pinhole.k1 = pinhole.k2 = pinhole.p1 = pinhole.p2 = pinhole.k3 = 0;
  auto ideal = mocks::SceneRenderer::create(*scene_, pinhole);
  ASSERT_TRUE(ideal) << ideal.error();
  const geo::Pose pose = geo::look_at({0.08, -0.05, 0.6}, {0.0, 0.0, 0.05}, {0, -1, 0});
  const cv::Mat lens = render(pose);
  cv::Mat flat;
  ASSERT_TRUE((*ideal)->render(pose, flat));
  cv::Mat map(camera_.height, camera_.width, CV_32FC2);
  for (int y = 0; y < camera_.height; ++y)
    for (int x = 0; x < camera_.width; ++x) {
      const Eigen::Vector2d xu = geo::pixel_to_normalized(camera_, {double(x), double(y)});
      map.at<cv::Vec2f>(y, x) = {float(pinhole.fx * xu.x() + pinhole.cx), float(pinhole.fy * xu.y() + pinhole.cy)};
    }
  cv::Mat expected;
  cv::remap(flat, expected, map, cv::noArray(), cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  const cv::Rect inner(8, 8, camera_.width - 16, camera_.height - 16);
  const double matched = predict::psnr_db(lens(inner), expected(inner));
  const double ignored = predict::psnr_db(lens(inner), flat(inner));
  EXPECT_GT(matched, 30.0) << "matched " << matched << " dB, without the lens " << ignored << " dB";
  EXPECT_GT(matched, ignored + 8.0);
  RecordProperty("matched_db", std::to_string(matched));
  RecordProperty("without_lens_db", std::to_string(ignored));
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
  const int n = cv::countNonZero(valid);
  EXPECT_GT(n, 0.6 * valid.total());
  // PSNR over the pixels the prediction covers only.
  auto masked_psnr = [&](const cv::Mat& x, const cv::Mat& y) {
    const double mse = cv::norm(x, y, cv::NORM_L2SQR, valid) / (3.0 * n);
    return 10.0 * std::log10(255.0 * 255.0 / std::max(mse, 1e-10));
  };
  const double predicted_psnr = masked_psnr(predicted, img_b);
  EXPECT_GT(predicted_psnr, 27.0);
  EXPECT_GT(predicted_psnr, masked_psnr(img_a, img_b) + 8.0);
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
