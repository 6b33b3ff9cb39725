#include "mocks/camera/chessboard_view.h"

#include <cmath>

namespace pd::mocks {

cv::Mat render_chessboard(const geo::CameraIntrinsics& camera, const geo::Pose& T_camera_board,
                          const ChessboardSpec& board, double noise_sigma, uint64_t seed) {
  cv::Mat out(camera.height, camera.width, CV_8UC1, cv::Scalar(90));   // a grey background
  const geo::Pose T_board_camera = T_camera_board.inverse();
  const geo::Vec3 o = T_board_camera.translation();
  const double s = board.square_m;
  const double x0 = -(1 + board.margin_squares) * s, x1 = (board.cols + board.margin_squares) * s;
  const double y0 = -(1 + board.margin_squares) * s, y1 = (board.rows + board.margin_squares) * s;
  constexpr int kSub = 4;
  for (int v = 0; v < camera.height; ++v)
    for (int u = 0; u < camera.width; ++u) {
      int sum = 0, hits = 0;
      for (int a = 0; a < kSub; ++a)
        for (int b = 0; b < kSub; ++b) {
          const Eigen::Vector2d px(u + (b + 0.5) / kSub - 0.5, v + (a + 0.5) / kSub - 0.5);
          const Eigen::Vector2d xn = geo::pixel_to_normalized(camera, px);
          const geo::Vec3 d = T_board_camera.linear() * geo::Vec3(xn.x(), xn.y(), 1.0);
          if (std::abs(d.z()) < 1e-12) continue;
          const double t = -o.z() / d.z();
          if (t <= 0) continue;
          const double x = o.x() + t * d.x(), y = o.y() + t * d.y();
          if (x < x0 || x > x1 || y < y0 || y > y1) continue;
          ++hits;
          // Squares between inner corners: (0,0)..(s,s) is black, alternating; the border white.
          const int i = static_cast<int>(std::floor(x / s)), j = static_cast<int>(std::floor(y / s));
          const bool inside = i >= -1 && i < board.cols && j >= -1 && j < board.rows;
          sum += (inside && ((i + j) % 2 == 0)) ? 20 : 235;
        }
      if (hits == kSub * kSub) out.at<uint8_t>(v, u) = static_cast<uint8_t>(sum / hits);
      else if (hits) out.at<uint8_t>(v, u) = static_cast<uint8_t>((sum + 90 * (kSub * kSub - hits)) / (kSub * kSub));
    }
  if (noise_sigma > 0) {
    cv::Mat noise(out.size(), CV_16SC1), wide;
    cv::RNG rng(seed);
    rng.fill(noise, cv::RNG::NORMAL, 0, noise_sigma);
    out.convertTo(wide, CV_16SC1);
    wide += noise;
    wide.convertTo(out, CV_8UC1);
  }
  return out;
}

}  // namespace pd::mocks
