// Intrinsic calibration on chessboard views rendered through a known lens, and hand-eye
// calibration on synthetic arm and board poses with known truth.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>

#include "core/calib/camera_calibration.h"
#include "mocks/camera/chessboard_view.h"

namespace pd::calib {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// A board about 0.5 m in front of the camera, tilted by (ax, ay) and shifted in the image.
geo::Pose board_pose(double ax, double ay, double dx, double dy, double z) {
  const geo::Mat3 R = geo::rot_x(ax) * geo::rot_y(ay);
  // Centre the 9x6 board (0.2 x 0.125 m of inner corners) on (dx, dy, z).
  const geo::Vec3 centre(dx, dy, z);
  return geo::make_pose(R, centre - R * geo::Vec3(0.1, 0.0625, 0.0));
}

std::vector<NamedImage> views(const geo::CameraIntrinsics& cam, const mocks::ChessboardSpec& board) {
  const double tilts[][4] = {{0, 0, 0, 0},           {25, 0, 0, 0},        {-25, 0, 0, 0},      {0, 25, 0, 0},
                             {0, -25, 0, 0},         {20, 20, 0.05, 0.03}, {-20, 20, -0.05, 0}, {20, -20, 0.04, -0.04},
                             {-15, -25, -0.06, 0.05}, {10, 30, 0.08, -0.03}, {30, -10, -0.02, 0.06}, {-30, 10, 0.06, 0.05}};
  std::vector<NamedImage> out;
  int k = 0;
  for (const auto& t : tilts) {
    const geo::Pose T = board_pose(t[0] * kDeg, t[1] * kDeg, t[2], t[3], 0.42 + 0.02 * (k % 3));
    out.push_back({"view" + std::to_string(k), mocks::render_chessboard(cam, T, board, 1.0, static_cast<uint64_t>(k + 1))});
    ++k;
  }
  return out;
}

TEST(CameraCalibration, RecoversTheLensFromRenderedChessboards) {
  const geo::CameraIntrinsics truth = geo::CameraIntrinsics::elbow_camera(640, 480);
  const mocks::ChessboardSpec board{9, 6, 0.025, 1};
  auto images = views(truth, board);
  images.push_back({"blank", cv::Mat(480, 640, CV_8UC1, cv::Scalar(128))});   // no board: rejected
  auto r = calibrate_camera(images, {9, 6, 0.025});
  ASSERT_TRUE(r) << r.error();
  EXPECT_EQ(r->used_views(), 12);
  EXPECT_FALSE(r->views.back().found);
  EXPECT_EQ(r->views.back().name, "blank");
  const auto& k = r->intrinsics;
  std::printf("recovered fx %.2f fy %.2f cx %.2f cy %.2f k1 %.4f (truth %.1f %.1f %.1f %.1f %.4f), RMS %.3f px\n", k.fx,
              k.fy, k.cx, k.cy, k.k1, truth.fx, truth.fy, truth.cx, truth.cy, truth.k1, r->rms_px);
  EXPECT_NEAR(k.fx, truth.fx, 0.005 * truth.fx);
  EXPECT_NEAR(k.fy, truth.fy, 0.005 * truth.fy);
  EXPECT_NEAR(k.cx, truth.cx, 0.005 * truth.cx);
  EXPECT_NEAR(k.cy, truth.cy, 0.005 * truth.cy);
  EXPECT_NEAR(k.k1, truth.k1, 0.02);
  EXPECT_LT(r->rms_px, 0.3);
  for (const auto& v : r->views) {
    if (v.found) {
      EXPECT_LT(v.rms_px, 0.5) << v.name;
    }
  }
  // The first view's board pose comes back too (for hand-eye).
  const geo::Pose T0 = board_pose(0, 0, 0, 0, 0.42);
  EXPECT_LT((r->views[0].T_camera_board.translation() - T0.translation()).norm(), 0.002);

  // The YAML file OpenCV's tools read, and back.
  const auto path = std::filesystem::temp_directory_path() / ("pd_cam_" + std::to_string(::getpid()) + ".yml");
  ASSERT_TRUE(write_opencv_yaml(*r, path.string()));
  auto back = read_opencv_yaml(path.string());
  ASSERT_TRUE(back) << back.error();
  EXPECT_DOUBLE_EQ(back->fx, k.fx);
  EXPECT_DOUBLE_EQ(back->k3, k.k3);
  EXPECT_EQ(back->width, 640);
  std::ifstream in(path);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (const char* key : {"camera_matrix", "distortion_coefficients", "image_width", "image_height", "avg_reprojection_error"})
    EXPECT_NE(text.find(key), std::string::npos) << key;
  std::filesystem::remove(path);
}

TEST(CameraCalibration, TooFewViewsAndBadInputAreRefusedByName) {
  const geo::CameraIntrinsics cam = geo::CameraIntrinsics::elbow_camera(640, 480);
  std::vector<NamedImage> two = {{"a", mocks::render_chessboard(cam, board_pose(0, 0, 0, 0, 0.45), {9, 6, 0.025, 1})},
                                 {"b", cv::Mat(480, 640, CV_8UC1, cv::Scalar(0))}};
  auto r = calibrate_camera(two, {9, 6, 0.025});
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().find("found in 1 of 2 images; at least 3"), std::string::npos) << r.error();
  two.push_back({"small", cv::Mat(240, 320, CV_8UC1, cv::Scalar(0))});
  r = calibrate_camera(two, {9, 6, 0.025});
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().find("small: 320x240, the first image is 640x480"), std::string::npos) << r.error();
  EXPECT_FALSE(parse_pattern("chessboard:9x", 0.025));
  EXPECT_FALSE(parse_pattern("circles:9x6", 0.025));
  EXPECT_FALSE(parse_pattern("chessboard:9x6", 0.0));
  ASSERT_TRUE(parse_pattern("chessboard:9x6", 0.025));
  EXPECT_EQ(parse_pattern("chessboard:9x6", 0.025)->rows, 6);
  EXPECT_NE(read_opencv_yaml("/nonexistent.yml").error().find("/nonexistent.yml"), std::string::npos);
}

TEST(HandEye, RecoversTheCameraMountFromSyntheticPoses) {
  const geo::Pose T_elbow_camera = geo::make_pose(geo::rot_z(4 * kDeg) * geo::rot_x(-93 * kDeg), {0.03, -0.05, 0.12});
  const geo::Pose T_base_board = geo::make_pose(geo::rot_y(10 * kDeg), {0.6, 0.1, 0.2});
  std::mt19937 rng(11);
  std::normal_distribution<double> mm(0.0, 0.0002), deg(0.0, 0.02 * kDeg);
  std::uniform_real_distribution<double> a(-30 * kDeg, 30 * kDeg), p(-0.1, 0.1);
  std::vector<geo::Pose> arm, board;
  for (int i = 0; i < 15; ++i) {
    const geo::Pose T_base_elbow =
        geo::make_pose(geo::rot_z(a(rng)) * geo::rot_y(a(rng)) * geo::rot_x(a(rng)), {0.2 + p(rng), p(rng), 0.4 + p(rng)});
    geo::Pose T_cb = (T_base_elbow * T_elbow_camera).inverse() * T_base_board;
    // The board pose from images is not exact: a fraction of a millimetre and a few hundredths of a degree.
    T_cb = geo::make_pose(geo::rot_x(deg(rng)) * geo::rot_y(deg(rng)) * T_cb.linear(),
                          T_cb.translation() + geo::Vec3(mm(rng), mm(rng), mm(rng)));
    arm.push_back(T_base_elbow);
    board.push_back(T_cb);
  }
  auto r = calibrate_hand_eye(arm, board);
  ASSERT_TRUE(r) << r.error();
  EXPECT_LT((r->T_elbow_camera.translation() - T_elbow_camera.translation()).norm(), 0.001);
  EXPECT_LT(geo::rotation_angle(r->T_elbow_camera.linear(), T_elbow_camera.linear()), 0.1 * kDeg);
  EXPECT_LT(r->residual_mm, 1.0);
  EXPECT_LT(r->residual_deg, 0.1);
  auto few = calibrate_hand_eye({arm[0], arm[1]}, {board[0], board[1]});
  ASSERT_FALSE(few);
  EXPECT_NE(few.error().find("2 pose pairs; at least 3"), std::string::npos);
  EXPECT_FALSE(calibrate_hand_eye({arm[0], arm[1], arm[2]}, {board[0]}));
}

}  // namespace
}  // namespace pd::calib
