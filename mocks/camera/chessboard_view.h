#pragma once
// A chessboard as the simulated camera sees it: a planar board of squares at a pose, through
// the camera's intrinsics and lens distortion, supersampled (4x4 per pixel) so that edges are
// graded as a real sensor grades them, with optional sensor noise. Ground truth for testing
// intrinsic and hand-eye calibration.
#include <opencv2/core.hpp>

#include "core/geometry/camera_model.h"
#include "core/geometry/pose.h"

namespace pd::mocks {

struct ChessboardSpec {
  int cols = 9, rows = 6;     // inner corners
  double square_m = 0.025;
  double margin_squares = 1;  // white border around the squares, in squares
};

// 8-bit grey. The board's origin is its first inner corner, x along cols, y along rows.
cv::Mat render_chessboard(const geo::CameraIntrinsics& camera, const geo::Pose& T_camera_board,
                          const ChessboardSpec& board, double noise_sigma = 0.0, uint64_t seed = 1);

}  // namespace pd::mocks
