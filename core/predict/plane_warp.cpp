#include "core/predict/plane_warp.h"

#include <opencv2/imgproc.hpp>

namespace pd::predict {

Eigen::Matrix3d plane_homography(const geo::Pose& T_world_src, const geo::Pose& T_world_dst, const Plane& plane) {
  // Plane in destination coordinates: n_d . X = d_d.
  const geo::Vec3 n_d = T_world_dst.linear().transpose() * plane.normal;
  const double d_d = plane.offset - plane.normal.dot(T_world_dst.translation());
  const geo::Pose T_src_dst = T_world_src.inverse() * T_world_dst;
  // X_src = R X_dst + t = (R + t n_d^T / d_d) X_dst on the plane.
  return T_src_dst.linear() + T_src_dst.translation() * n_d.transpose() / d_d;
}

PlaneWarp::PlaneWarp(const geo::CameraIntrinsics& dst, int grid_step) : dst_(dst), step_(std::max(1, grid_step)) {
  grid_w_ = (dst.width - 1 + step_ - 1) / step_ + 1;
  grid_h_ = (dst.height - 1 + step_ - 1) / step_ + 1;
  grid_normalized_.reserve(static_cast<size_t>(grid_w_) * grid_h_);
  for (int gy = 0; gy < grid_h_; ++gy)
    for (int gx = 0; gx < grid_w_; ++gx)
      grid_normalized_.push_back(geo::pixel_to_normalized(dst, {double(gx * step_), double(gy * step_)}));
  grid_map_.create(grid_h_, grid_w_, CV_32FC2);
  map_.create(dst.height, dst.width, CV_32FC2);
}

void PlaneWarp::warp(const cv::Mat& src, const geo::CameraIntrinsics& c, const Eigen::Matrix3d& H, cv::Mat& out) {
  constexpr float kOutside = -1.0e5f;
  for (int gy = 0; gy < grid_h_; ++gy) {
    auto* row = grid_map_.ptr<cv::Vec2f>(gy);
    for (int gx = 0; gx < grid_w_; ++gx) {
      const Eigen::Vector2d& xu = grid_normalized_[static_cast<size_t>(gy) * grid_w_ + gx];
      const Eigen::Vector3d p = H * Eigen::Vector3d(xu.x(), xu.y(), 1.0);
      if (p.z() <= 1e-9) {
        row[gx] = {kOutside, kOutside};   // the ray misses the plane in front of the source
        continue;
      }
      const Eigen::Vector2d d = geo::distort(c, {p.x() / p.z(), p.y() / p.z()});
      row[gx] = {static_cast<float>(c.fx * d.x() + c.cx), static_cast<float>(c.fy * d.y() + c.cy)};
    }
  }
  // Bilinear interpolation of the grid to every pixel.
  const float inv = 1.0f / static_cast<float>(step_);
  for (int y = 0; y < dst_.height; ++y) {
    const int gy = std::min(y / step_, grid_h_ - 2 < 0 ? 0 : grid_h_ - 2);
    const float fy = std::min(1.0f, (y - gy * step_) * inv);
    const auto* r0 = grid_map_.ptr<cv::Vec2f>(gy);
    const auto* r1 = grid_map_.ptr<cv::Vec2f>(std::min(gy + 1, grid_h_ - 1));
    auto* m = map_.ptr<cv::Vec2f>(y);
    for (int x = 0; x < dst_.width; ++x) {
      const int gx = std::min(x / step_, grid_w_ - 2 < 0 ? 0 : grid_w_ - 2);
      const float fx = std::min(1.0f, (x - gx * step_) * inv);
      const int gx1 = std::min(gx + 1, grid_w_ - 1);
      const cv::Vec2f top = r0[gx] * (1.0f - fx) + r0[gx1] * fx;
      const cv::Vec2f bottom = r1[gx] * (1.0f - fx) + r1[gx1] * fx;
      m[x] = top * (1.0f - fy) + bottom * fy;
    }
  }
  cv::remap(src, out, map_, cv::noArray(), cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar::all(0));
}

void PlaneWarp::warp(const cv::Mat& src, const geo::CameraIntrinsics& c, const geo::Pose& T_world_src,
                     const geo::Pose& T_world_dst, const Plane& plane, cv::Mat& out) {
  warp(src, c, plane_homography(T_world_src, T_world_dst, plane), out);
}

}  // namespace pd::predict
