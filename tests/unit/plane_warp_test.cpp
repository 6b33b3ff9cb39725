// The plane warp against analytic truth: the homography against projected plane points,
// the warp against OpenCV's warpPerspective (no distortion) and an exact per-pixel map
// (with distortion), and the identity when the desired pose is the frame's own.
#include <gtest/gtest.h>

#include <numbers>
#include <random>

#include <opencv2/imgproc.hpp>

#include "core/predict/plane_warp.h"
#include "core/predict/predictor.h"
#include "core/predict/scene_plane.h"

namespace pd::predict {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

cv::Mat test_image(int w, int h) {
  // Smooth enough for bilinear sampling to be accurate, varied enough to catch misalignment.
  cv::Mat img(h, w, CV_8UC3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      img.at<cv::Vec3b>(y, x) = {static_cast<uchar>(128 + 100 * std::sin(x * 0.05) * std::cos(y * 0.04)),
                                 static_cast<uchar>(128 + 90 * std::sin(x * 0.021 + y * 0.033)),
                                 static_cast<uchar>((x + 2 * y) % 256 / 2 + 60)};
  return img;
}

double mean_abs_diff(const cv::Mat& a, const cv::Mat& b, const cv::Rect& roi) {
  cv::Mat d;
  cv::absdiff(a(roi), b(roi), d);
  const cv::Scalar m = cv::mean(d);
  return (m[0] + m[1] + m[2]) / 3.0;
}

const geo::Pose kSource = geo::look_at({0.05, -0.02, 0.8}, {0.0, 0.0, 0.0}, {0, -1, 0});

geo::Pose moved(const geo::Pose& p, const geo::Vec3& dt, const geo::Mat3& dR) {
  return geo::make_pose(p.linear() * dR, p.translation() + dt);
}

TEST(PlaneHomography, MapsPlanePointsBetweenTheTwoViews) {
  const Plane plane{geo::Vec3(0.1, -0.2, 1.0).normalized(), 0.05};
  const geo::Pose dst = moved(kSource, {0.08, -0.05, -0.1}, geo::rot_y(6 * kDeg) * geo::rot_x(-4 * kDeg));
  const Eigen::Matrix3d H = plane_homography(kSource, dst, plane);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  for (int i = 0; i < 50; ++i) {
    // A point on the plane: pick x, y and solve for z.
    const double x = u(rng), y = u(rng);
    const double z = (plane.offset - plane.normal.x() * x - plane.normal.y() * y) / plane.normal.z();
    const geo::Vec3 X(x, y, z);
    const geo::Vec3 in_dst = dst.inverse() * X, in_src = kSource.inverse() * X;
    const Eigen::Vector3d mapped = H * Eigen::Vector3d(in_dst.x() / in_dst.z(), in_dst.y() / in_dst.z(), 1.0);
    EXPECT_NEAR(mapped.x() / mapped.z(), in_src.x() / in_src.z(), 1e-12);
    EXPECT_NEAR(mapped.y() / mapped.z(), in_src.y() / in_src.z(), 1e-12);
  }
}

TEST(PlaneHomography, IsTheIdentityForTheFramesOwnPose) {
  const Eigen::Matrix3d H = plane_homography(kSource, kSource, fronto_parallel_plane(kSource, 0.8));
  EXPECT_TRUE(H.isApprox(Eigen::Matrix3d::Identity(), 1e-12));
}

TEST(PlaneWarp, IdentityWhenTheDesiredPoseIsTheFramesOwn) {
  const auto cam = geo::CameraIntrinsics::elbow_camera(640, 480);
  const cv::Mat src = test_image(640, 480);
  PlaneWarp warp(cam);
  cv::Mat out;
  ASSERT_TRUE(warp.warp(src, cam, kSource, kSource, fronto_parallel_plane(kSource, 0.8), out));
  ASSERT_EQ(out.size(), src.size());
  EXPECT_LT(mean_abs_diff(out, src, {2, 2, 636, 476}), 0.3);
  cv::Mat d;
  cv::absdiff(out(cv::Rect(2, 2, 636, 476)), src(cv::Rect(2, 2, 636, 476)), d);
  double max_diff = 0;
  cv::minMaxLoc(d.reshape(1), nullptr, &max_diff);
  EXPECT_LE(max_diff, 2.0);
}

TEST(PlaneWarp, MatchesTheAnalyticHomographyWithoutDistortion) {
  geo::CameraIntrinsics cam;   // pinhole, 640x480
  const cv::Mat src = test_image(640, 480);
  const geo::Pose dst = moved(kSource, {0.05, 0.03, -0.06}, geo::rot_y(3 * kDeg) * geo::rot_z(5 * kDeg));
  const Plane plane = fronto_parallel_plane(kSource, 0.7);
  const Eigen::Matrix3d H = plane_homography(kSource, dst, plane);
  // In pixels: src_px = K H K^-1 dst_px, which warpPerspective applies with WARP_INVERSE_MAP.
  const Eigen::Matrix3d Hpx = cam.K() * H * cam.K().inverse();
  cv::Mat M(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) M.at<double>(r, c) = Hpx(r, c);
  cv::Mat expected, got;
  cv::warpPerspective(src, expected, M, src.size(), cv::INTER_LINEAR | cv::WARP_INVERSE_MAP);
  PlaneWarp warp(cam);
  ASSERT_TRUE(warp.warp(src, cam, kSource, dst, plane, got));
  EXPECT_LT(mean_abs_diff(got, expected, {40, 40, 560, 400}), 0.05);
}

TEST(PlaneWarp, HonoursLensDistortionOnBothSides) {
  const auto cam = geo::CameraIntrinsics::elbow_camera(640, 480);
  const cv::Mat src = test_image(640, 480);
  const geo::Pose dst = moved(kSource, {-0.04, 0.02, 0.05}, geo::rot_x(4 * kDeg));
  const Plane plane = fronto_parallel_plane(kSource, 0.75);
  const Eigen::Matrix3d H = plane_homography(kSource, dst, plane);
  // The exact map, pixel by pixel, without the warp's grid.
  cv::Mat map(480, 640, CV_32FC2);
  for (int y = 0; y < 480; ++y)
    for (int x = 0; x < 640; ++x) {
      const Eigen::Vector2d xu = geo::pixel_to_normalized(cam, {double(x), double(y)});
      const Eigen::Vector3d p = H * Eigen::Vector3d(xu.x(), xu.y(), 1.0);
      const Eigen::Vector2d d = geo::distort(cam, {p.x() / p.z(), p.y() / p.z()});
      map.at<cv::Vec2f>(y, x) = {float(cam.fx * d.x() + cam.cx), float(cam.fy * d.y() + cam.cy)};
    }
  cv::Mat expected, got;
  cv::remap(src, expected, map, cv::noArray(), cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar::all(0));
  PlaneWarp warp(cam);
  ASSERT_TRUE(warp.warp(src, cam, kSource, dst, plane, got));
  EXPECT_LT(mean_abs_diff(got, expected, {40, 40, 560, 400}), 0.05);
  // The grid is an approximation of that map, and a close one at every step it may use.
  for (int step : {4, 8, 16, 32}) {
    PlaneWarp coarse(cam, step);
    cv::Mat g;
    ASSERT_TRUE(coarse.warp(src, cam, kSource, dst, plane, g));
    EXPECT_LT(mean_abs_diff(g, expected, {0, 0, 640, 480}), 0.1) << "grid step " << step;
  }
  // And ignoring the lens would be visibly wrong.
  geo::CameraIntrinsics pinhole = cam;
  pinhole.k1 = pinhole.k2 = pinhole.p1 = pinhole.p2 = pinhole.k3 = 0;
  PlaneWarp naive(pinhole);
  cv::Mat wrong;
  ASSERT_TRUE(naive.warp(src, pinhole, kSource, dst, plane, wrong));
  EXPECT_GT(mean_abs_diff(wrong, expected, {0, 0, 640, 480}), 3.0);
}

TEST(PlaneWarp, PixelsThatSeeNoSourceAreBlack) {
  const auto cam = geo::CameraIntrinsics::elbow_camera(320, 240);
  const cv::Mat src = test_image(320, 240);
  const geo::Pose dst = moved(kSource, {0.3, 0, 0}, geo::Mat3::Identity());
  PlaneWarp warp(cam);
  cv::Mat out;
  ASSERT_TRUE(warp.warp(src, cam, kSource, dst, fronto_parallel_plane(kSource, 0.8), out));
  // The camera moved right: the right part of the view has no source.
  EXPECT_EQ(out.at<cv::Vec3b>(120, 310), cv::Vec3b(0, 0, 0));
  EXPECT_NE(out.at<cv::Vec3b>(120, 10), cv::Vec3b(0, 0, 0));
}

TEST(ScenePlane, FitsPointsOnATiltedPlane) {
  const geo::Vec3 n = geo::Vec3(0.2, 0.1, 1.0).normalized();
  std::vector<geo::Vec3> pts;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  for (int i = 0; i < 40; ++i) {
    const double x = u(rng), y = u(rng);
    pts.emplace_back(x, y, (0.04 - n.x() * x - n.y() * y) / n.z());
  }
  auto p = fit_plane(pts, kSource);
  ASSERT_TRUE(p);
  // Oriented along the view: the camera looks down, so the normal points down too.
  EXPECT_LT((p->normal + n).norm(), 1e-9);
  EXPECT_NEAR(p->offset, -0.04, 1e-9);
}

TEST(ScenePlane, FewOrCollinearPointsSetTheDepthOnly) {
  auto one = fit_plane(std::vector<geo::Vec3>{{0.05, -0.02, 0.1}}, kSource);
  ASSERT_TRUE(one);
  EXPECT_TRUE(one->normal.isApprox(kSource.linear().col(2)));
  EXPECT_NEAR(one->distance_to({0.05, -0.02, 0.1}), 0.0, 1e-12);
  const std::vector<geo::Vec3> line{{0, 0, 0}, {0.1, 0, 0}, {0.2, 0, 0}, {0.3, 0, 0}};
  auto l = fit_plane(line, kSource);
  ASSERT_TRUE(l);
  EXPECT_TRUE(l->normal.isApprox(kSource.linear().col(2)));
  EXPECT_FALSE(fit_plane(std::vector<geo::Vec3>{{0, 0, 2.0}}, kSource));   // behind the camera
  EXPECT_FALSE(fit_plane(std::vector<geo::Vec3>{}, kSource));
}

TEST(PlaneWarp, RefusesImagesThatDoNotMatchTheirCamera) {
  const auto cam = geo::CameraIntrinsics::elbow_camera(320, 240);
  PlaneWarp warp(cam);
  cv::Mat out;
  const Plane plane = fronto_parallel_plane(kSource, 0.8);
  auto wrong_size = warp.warp(cv::Mat(200, 320, CV_8UC3, cv::Scalar::all(9)), cam, kSource, kSource, plane, out);
  ASSERT_FALSE(wrong_size);
  EXPECT_NE(wrong_size.error().find("320x200"), std::string::npos);
  EXPECT_FALSE(warp.warp(cv::Mat(240, 320, CV_32FC3), cam, kSource, kSource, plane, out));
  EXPECT_TRUE(out.empty());
}


TEST(Predictor, UsesTheDefaultPlaneUntilScenePointsArriveThenTheFittedOne) {
  const auto cam = geo::CameraIntrinsics::elbow_camera(320, 240);
  Predictor predictor({0.8, 8}, cam);
  ReceivedFrame f{test_image(320, 240), cam, kSource, {}, 7};
  const geo::Pose desired = moved(kSource, {0.02, 0, 0}, geo::Mat3::Identity());
  const Prediction first = predictor.predict(f, desired);
  EXPECT_EQ(first.mode, Mode::Plane);
  EXPECT_EQ(first.source_sequence, 7u);
  EXPECT_NE(first.reason.find("0.80 m"), std::string::npos);
  EXPECT_NEAR(predictor.plane().distance_to(kSource.translation()), -0.8, 1e-12);
  // Points of a table at z = 0.05: the plane follows them.
  std::vector<geo::Vec3> table;
  for (double x = -0.2; x <= 0.2; x += 0.1)
    for (double y = -0.2; y <= 0.2; y += 0.1) table.emplace_back(x, y, 0.05);
  predictor.set_scene_points(table);
  const Prediction second = predictor.predict(f, desired);
  EXPECT_EQ(second.mode, Mode::Plane);
  EXPECT_NE(second.reason.find("25 scene points"), std::string::npos);
  EXPECT_NEAR(predictor.plane().distance_to({0.3, -0.1, 0.05}), 0.0, 1e-9);
}

TEST(Predictor, FallsBackToTheDelayedFrameAndSaysWhy) {
  const auto cam = geo::CameraIntrinsics::elbow_camera(320, 240);
  Predictor predictor({0.8, 8}, cam);
  // The desired camera has gone past the plane: no transfer through it makes sense.
  ReceivedFrame f{test_image(320, 240), cam, kSource, {}, 1};
  const geo::Pose beyond = moved(kSource, kSource.linear().col(2) * 1.0, geo::Mat3::Identity());
  const Prediction p = predictor.predict(f, beyond);
  EXPECT_EQ(p.mode, Mode::Delayed);
  EXPECT_NE(p.reason.find("behind"), std::string::npos);
  // A frame whose image does not match its intrinsics.
  ReceivedFrame bad{test_image(160, 120), cam, kSource, {}, 2};
  const Prediction q = predictor.predict(bad, kSource);
  EXPECT_EQ(q.mode, Mode::Delayed);
  EXPECT_NE(q.reason.find("160x120"), std::string::npos);
}

}  // namespace
}  // namespace pd::predict
