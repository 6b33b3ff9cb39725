#pragma once
// Intrinsic calibration from chessboard views (OpenCV: corner detection with sub-pixel
// refinement, calibrateCamera with the 5-parameter radial-tangential model) and hand-eye
// calibration from arm and board poses (OpenCV calibrateHandEye), each with its residuals.
// The result file is OpenCV FileStorage YAML with the keys OpenCV's own tools write, so they
// read it back.
#include <expected>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "core/geometry/camera_model.h"
#include "core/geometry/pose.h"

namespace pd::calib {

struct Chessboard {
  int cols = 9, rows = 6;   // inner corners
  double square_m = 0.025;
};
// "chessboard:COLSxROWS"
std::expected<Chessboard, std::string> parse_pattern(const std::string& spec, double square_m);

struct ViewResult {
  std::string name;
  bool found = false;
  double rms_px = 0;             // reprojection error of this view's corners
  geo::Pose T_camera_board;      // where the board was (for hand-eye)
};

struct CalibrationResult {
  geo::CameraIntrinsics intrinsics;
  double rms_px = 0;             // over all corners of all used views
  std::vector<ViewResult> views; // in input order; found == false for rejected ones
  int used_views() const;
};

struct NamedImage {
  std::string name;
  cv::Mat image;   // grey or BGR/RGB, 8-bit
};

// Needs at least 3 views with the board found; every view's outcome is reported.
std::expected<CalibrationResult, std::string> calibrate_camera(const std::vector<NamedImage>& images,
                                                               const Chessboard& board);

std::expected<void, std::string> write_opencv_yaml(const CalibrationResult& r, const std::string& path);
std::expected<geo::CameraIntrinsics, std::string> read_opencv_yaml(const std::string& path);

struct HandEyeResult {
  geo::Pose T_elbow_camera;      // the camera in the arm link it is mounted on
  double residual_mm = 0;        // RMS disagreement of the board's world position across pairs
  double residual_deg = 0;
};
// Pairs of (T_base_elbow from the arm's kinematics, T_camera_board from the images); the
// board is fixed in the world. At least 3 pairs with rotation about two different axes.
std::expected<HandEyeResult, std::string> calibrate_hand_eye(const std::vector<geo::Pose>& T_base_elbow,
                                                             const std::vector<geo::Pose>& T_camera_board);

}  // namespace pd::calib
